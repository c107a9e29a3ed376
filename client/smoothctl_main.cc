// smoothctl: the command-line client of smoothd.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "client/commands.h"
#include "client/exit_codes.h"
#include "smoothd_version.h"

namespace {

using smoothd::client::Subcommand;

const std::vector<Subcommand>& Subcommands() {
  static const auto* subcommands = new std::vector<Subcommand>{
      smoothd::client::SmoothSubcommand(),       smoothd::client::StreamSubcommand(),
      smoothd::client::StudySubcommand(),        smoothd::client::BatchSubcommand(),
      smoothd::client::DemoSubcommand(),         smoothd::client::HealthSubcommand(),
      smoothd::client::CapabilitiesSubcommand(), smoothd::client::ReportSubcommand(),
  };
  return *subcommands;
}

void Usage(FILE* out) {
  std::fprintf(out,
               "smoothctl %s: the command-line client of smoothd, the motion-capture smoothing "
               "service.\n\nUsage: smoothctl SUBCOMMAND [args] [flags]   "
               "(smoothctl SUBCOMMAND --help for its own)\n\nSubcommands:\n",
               SMOOTHD_VERSION);
  for (const Subcommand& s : Subcommands()) {
    std::fprintf(out, "  %-14s %s\n", s.name.c_str(), s.summary.c_str());
  }
  std::fprintf(
      out,
      "\nCommon flags: --server HOST:PORT (default 127.0.0.1:50051, or $SMOOTHD_SERVER), "
      "--timeout DURATION.\n\nExit codes: 0 ok; 1 a channel or rotation group needs review (with "
      "--strict); 2 usage; 3 server or network error; 4 bad input file; 5 an output could not "
      "be written (OUT is left as it was).\n");
}

}  // namespace

int main(int argc, char** argv) {
  using smoothd::client::kExitOk;
  using smoothd::client::kExitUsage;
  if (argc < 2) {
    Usage(stderr);
    return kExitUsage;
  }
  const std::string first = argv[1];
  if (first == "--help" || first == "-h" || first == "help") {
    Usage(stdout);
    return kExitOk;
  }
  if (first == "--version" || first == "-V" || first == "version") {
    std::printf("smoothctl %s\n", SMOOTHD_VERSION);
    return kExitOk;
  }
  const std::vector<std::string> words(argv + 2, argv + argc);
  for (const Subcommand& s : Subcommands()) {
    if (first == s.name) return smoothd::client::RunSubcommand(s, words);
  }
  std::fprintf(stderr, "smoothctl: unknown subcommand \"%s\"\n\n", first.c_str());
  Usage(stderr);
  return kExitUsage;
}
