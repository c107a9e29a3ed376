// A JSON string literal, for the summaries smoothctl writes.
#ifndef SMOOTHD_CLIENT_JSON_QUOTE_H_
#define SMOOTHD_CLIENT_JSON_QUOTE_H_

#include <cstdio>
#include <string>

namespace smoothd::client {

inline std::string JsonQuote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_JSON_QUOTE_H_
