// smoothctl's subcommands, each one file and one Subcommand (client/subcommand.h), listed by
// smoothctl_main.cc.
#ifndef SMOOTHD_CLIENT_COMMANDS_H_
#define SMOOTHD_CLIENT_COMMANDS_H_

#include <string>

#include "client/subcommand.h"

namespace smoothd::client {

Subcommand SmoothSubcommand();
Subcommand StreamSubcommand();
Subcommand StudySubcommand();
Subcommand BatchSubcommand();
Subcommand DemoSubcommand();
Subcommand HealthSubcommand();
Subcommand CapabilitiesSubcommand();
Subcommand ReportSubcommand();

// Where a report of the smoothed file `smoothed` goes by default: "smooth.report.html" beside
// "smooth.bvh".
std::string DefaultReportPath(const std::string& smoothed);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_COMMANDS_H_
