// smoothctl's subcommands. Each takes the words after its name and returns an exit code
// (client/exit_codes.h); each prints its own --help.
#ifndef SMOOTHD_CLIENT_COMMANDS_H_
#define SMOOTHD_CLIENT_COMMANDS_H_

#include <string>
#include <vector>

#include "client/args.h"

namespace smoothd::client {

using Words = std::vector<std::string>;

int RunDemo(const Words& args);
int RunSmooth(const Words& args);
int RunStream(const Words& args);
int RunStudy(const Words& args);
int RunBatch(const Words& args);
int RunHealth(const Words& args);
int RunCapabilities(const Words& args);

// --server and --timeout, shared by every subcommand that calls the server.
std::vector<FlagSpec> ConnectionFlags();

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_COMMANDS_H_
