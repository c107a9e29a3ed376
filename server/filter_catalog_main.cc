// smoothd_filter_catalog: writes this build's filter catalog (GetCapabilities without its
// limits: every filter, its parameters, their ranges, defaults and docs) to stdout as a C++
// source, for smoothctl to be built with (client/filter_catalog.h). Run by the build.
#include <cstdio>
#include <string>

#include "absl/strings/escaping.h"
#include "server/capabilities.h"

int main() {
  std::string bytes;
  if (!smoothd::server::MakeFilterCatalog().SerializeToString(&bytes)) return 1;
  std::printf(
      "// Generated at build time by smoothd_filter_catalog (server/filter_catalog_main.cc):\n"
      "// smoothd.v1.Capabilities, serialized, without limits. Do not edit.\n"
      "#include <string_view>\n\n"
      "namespace smoothd::client {\n\n"
      "extern const std::string_view kFilterCatalog;\n"
      "const std::string_view kFilterCatalog(\"%s\", %zu);\n\n"
      "}  // namespace smoothd::client\n",
      absl::CEscape(bytes).c_str(), bytes.size());
  return 0;
}
