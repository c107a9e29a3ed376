// Parsing one subcommand's words, with --help and usage errors handled the same way for all.
#ifndef SMOOTHD_CLIENT_COMMAND_LINE_H_
#define SMOOTHD_CLIENT_COMMAND_LINE_H_

#include <string>
#include <vector>

#include "absl/time/time.h"
#include "client/args.h"

namespace smoothd::client {

struct ParsedCommand {
  Args args;
  absl::Duration timeout = absl::Seconds(60);  // --timeout, when the command has it.
};

// Parses `words` against `specs` (plus --help). On --help prints `usage` and the flags to
// stdout and sets exit_code 0; on a usage error (unknown flag, positional count outside
// [min_positionals, max_positionals], bad --timeout) prints to stderr and sets exit_code 2.
// Returns false in both cases: the command returns exit_code.
bool ParseCommand(const std::vector<std::string>& words, std::vector<FlagSpec> specs,
                  const std::string& usage, size_t min_positionals, size_t max_positionals,
                  ParsedCommand& out, int& exit_code);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_COMMAND_LINE_H_
