// smoothctl: the command-line client of smoothd.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "client/commands.h"
#include "client/exit_codes.h"

namespace {

struct Subcommand {
  const char* name;
  int (*run)(const smoothd::client::Words&);
  const char* summary;
};

const Subcommand kSubcommands[] = {
    {"smooth", smoothd::client::RunSmooth,
     "Smooth a mocap file (BVH, ASF/AMC, CSV) with SmoothClip."},
    {"stream", smoothd::client::RunStream, "Replay a mocap file through StreamFilter; latency."},
    {"study", smoothd::client::RunStudy,
     "The paper's study on a clip's channel (Tables 4-7), and beyond."},
    {"batch", smoothd::client::RunBatch,
     "Smooth a library of clips over every replica, in parallel."},
    {"demo", smoothd::client::RunDemo,
     "The paper's noisy-sine case through the server (Tables 1-3)."},
    {"health", smoothd::client::RunHealth, "Is the server serving? (grpc.health.v1)"},
    {"capabilities", smoothd::client::RunCapabilities, "Filters, parameters, limits, version."},
};

void Usage(FILE* out) {
  std::fprintf(out,
               "smoothctl: the command-line client of smoothd, the motion-capture smoothing "
               "service.\n\nUsage: smoothctl SUBCOMMAND [args] [flags]   "
               "(smoothctl SUBCOMMAND --help for its own)\n\nSubcommands:\n");
  for (const Subcommand& s : kSubcommands) std::fprintf(out, "  %-14s %s\n", s.name, s.summary);
  std::fprintf(out,
               "\nCommon flags: --server HOST:PORT (default 127.0.0.1:50051, or $SMOOTHD_SERVER), "
               "--timeout DURATION.\n\nExit codes: 0 ok; 1 a channel needs review (with "
               "--strict); 2 usage; 3 server or network error; 4 bad input file.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "help") == 0 ||
      std::strcmp(argv[1], "-h") == 0) {
    Usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? smoothd::client::kExitUsage : smoothd::client::kExitOk;
  }
  const smoothd::client::Words words(argv + 2, argv + argc);
  for (const Subcommand& s : kSubcommands) {
    if (std::strcmp(argv[1], s.name) == 0) return s.run(words);
  }
  std::fprintf(stderr, "smoothctl: unknown subcommand \"%s\"\n\n", argv[1]);
  Usage(stderr);
  return smoothd::client::kExitUsage;
}
