#include "client/subcommand.h"

#include <cstdio>
#include <utility>

#include "absl/strings/str_cat.h"
#include "client/exit_codes.h"
#include "client/formats/file_io.h"

namespace smoothd::client {

std::vector<FlagSpec> ConnectionFlags() {
  return {{"server", "HOST:PORT", "The smoothd server.",
           absl::StrCat("$SMOOTHD_SERVER, else ", kDefaultServer), false},
          {"timeout", "DURATION", "Deadline of a call, retries included (30s, 5m).", "60s"},
          {"tls-ca", "FILE", "Use TLS; verify the server against this PEM CA bundle.", "plaintext",
           false},
          {"tls-cert", "FILE", "Mutual TLS: the client's PEM certificate (with --tls-key).", ""},
          {"tls-key", "FILE", "Mutual TLS: the client's PEM private key.", ""},
          {"token-file", "FILE", "Send the bearer token in FILE with every call.", ""}};
}

int Command::Fail(int code, absl::string_view message) const {
  std::fprintf(stderr, "smoothctl %s: %s\n", name.c_str(), std::string(message).c_str());
  return code;
}

int Command::ServerError(const absl::Status& status) const {
  return Fail(kExitServer, absl::StrCat(status.message(), " (server ", connection.address, ")"));
}

int Command::WriteError(const absl::Status& status) const {
  return Fail(IsWriteFailure(status) ? kExitWriteFailed : kExitBadInput, status.message());
}

int RunSubcommand(const Subcommand& subcommand, const std::vector<std::string>& words) {
  std::vector<FlagSpec> specs;
  if (subcommand.connects) specs = ConnectionFlags();
  if (subcommand.filters.has_value()) {
    for (FlagSpec& f : FilterFlags(*subcommand.filters)) specs.push_back(std::move(f));
  }
  specs.insert(specs.end(), subcommand.flags.begin(), subcommand.flags.end());
  specs.push_back({"help", "", "Show this help (also -h).", ""});

  for (const std::string& word : words) {
    if (word == "--") break;
    if (word == "-h" || word == "--help") {
      std::printf("%s\n", subcommand.usage.c_str());
      if (subcommand.filters.has_value()) {
        std::printf("%s\n", FilterParametersHelp(*subcommand.filters).c_str());
      }
      std::printf("Flags:\n%s", Args::Help(specs).c_str());
      return kExitOk;
    }
  }
  Command command;
  command.name = subcommand.name;
  auto usage_error = [&](absl::string_view error) {
    const std::string first_line = subcommand.usage.substr(0, subcommand.usage.find('\n'));
    std::fprintf(stderr, "%s\nsmoothctl %s: %s (see --help)\n", first_line.c_str(),
                 subcommand.name.c_str(), std::string(error).c_str());
    return kExitUsage;
  };
  absl::StatusOr<Args> args = Args::Parse(words, specs);
  if (!args.ok()) return usage_error(args.status().message());
  command.args = *std::move(args);
  const size_t given = command.args.positionals().size();
  if (given < subcommand.min_positionals || given > subcommand.max_positionals) {
    return usage_error("wrong number of arguments");
  }
  if (subcommand.connects) {
    const std::string timeout = command.args.Get("timeout");
    if (!absl::ParseDuration(timeout, &command.timeout)) {
      return usage_error("--timeout = \"" + timeout + "\": not a duration (e.g. 30s, 5m)");
    }
  }
  if (subcommand.filters.has_value()) {
    absl::StatusOr<FilterChoice> filter = FilterFromFlags(command.args);
    if (!filter.ok()) return command.Fail(kExitUsage, filter.status().message());
    command.filter = *std::move(filter);
  }
  if (subcommand.connects) {
    absl::StatusOr<Connection> connection = ConnectFromFlags(command.args);
    if (!connection.ok()) return command.Fail(kExitUsage, connection.status().message());
    command.connection = *std::move(connection);
  }
  return subcommand.run(command);
}

}  // namespace smoothd::client
