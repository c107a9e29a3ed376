#include "client/study_table.h"

#include "absl/strings/str_cat.h"
#include "client/table.h"

namespace smoothd::client {

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

std::string TextOf(const StudyTable& t, size_t left_column) {
  TextTable table(t.header);
  if (left_column > 0) table.SetLeftAligned(left_column);
  for (const auto& row : t.rows) table.AddRow(row);
  return table.Render();
}

std::string HtmlTable(const StudyTable& t) {
  std::string html = "<table><tr>";
  for (const std::string& h : t.header) absl::StrAppend(&html, "<th>", HtmlEscape(h), "</th>");
  absl::StrAppend(&html, "</tr>\n");
  for (const auto& row : t.rows) {
    absl::StrAppend(&html, "<tr>");
    for (const std::string& cell : row) absl::StrAppend(&html, "<td>", HtmlEscape(cell), "</td>");
    absl::StrAppend(&html, "</tr>\n");
  }
  return html + "</table>\n";
}

}  // namespace smoothd::client
