// The report page's own files (client/report/report.html, report.css, report_*.js), built into
// smoothctl by client/report/embed_assets.cmake so that a report needs nothing at view time.
#ifndef SMOOTHD_CLIENT_REPORT_REPORT_ASSETS_H_
#define SMOOTHD_CLIENT_REPORT_REPORT_ASSETS_H_

#include <string>

namespace smoothd::client {

// report.html, with {{TITLE}}, {{STYLE}}, {{SCRIPT}}, {{META}} and {{DATA}} to fill.
const std::string& ReportTemplate();
const std::string& ReportStyle();   // report.css
const std::string& ReportScript();  // report_*.js, concatenated in embed_assets.cmake's order.

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_REPORT_REPORT_ASSETS_H_
