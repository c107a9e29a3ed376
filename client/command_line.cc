#include "client/command_line.h"

#include <cstdio>

#include "client/exit_codes.h"

namespace smoothd::client {

bool ParseCommand(const std::vector<std::string>& words, std::vector<FlagSpec> specs,
                  const std::string& usage, size_t min_positionals, size_t max_positionals,
                  ParsedCommand& out, int& exit_code) {
  specs.push_back({"help", "", "Show this help.", ""});
  absl::StatusOr<Args> args = Args::Parse(words, specs);
  if (args.ok() && args->Has("help")) {
    std::printf("%s\nFlags:\n%s", usage.c_str(), Args::Help(specs).c_str());
    exit_code = kExitOk;
    return false;
  }
  std::string error;
  if (!args.ok()) {
    error = std::string(args.status().message());
  } else if (args->positionals().size() < min_positionals ||
             args->positionals().size() > max_positionals) {
    error = "wrong number of arguments";
  } else if (args->Has("timeout") || !args->Get("timeout").empty()) {
    if (!absl::ParseDuration(args->Get("timeout"), &out.timeout)) {
      error = "--timeout = \"" + args->Get("timeout") + "\": not a duration (e.g. 30s, 5m)";
    }
  }
  if (!error.empty()) {
    std::fprintf(stderr, "%s\nsmoothctl: %s (see --help)\n", usage.c_str(), error.c_str());
    exit_code = kExitUsage;
    return false;
  }
  out.args = *std::move(args);
  return true;
}

}  // namespace smoothd::client
