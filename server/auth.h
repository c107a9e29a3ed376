// Who may call: TLS (and mutual TLS) credentials for the listening port, and bearer tokens
// checked on every smoothd.v1 call (the health service stays open for probes).
#ifndef SMOOTHD_SERVER_AUTH_H_
#define SMOOTHD_SERVER_AUTH_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_context.h"

namespace smoothd::server {

struct TlsFiles {
  std::string cert;       // PEM certificate chain of the server.
  std::string key;        // PEM private key.
  std::string client_ca;  // PEM CA bundle: when set, clients must present a certificate it signed.
  bool enabled() const { return !cert.empty() || !key.empty() || !client_ca.empty(); }
};

// Plaintext when `tls` is empty; TLS, or mutual TLS with a client CA, otherwise. Errors name
// the flag (--tls_cert, --tls_key, --tls_client_ca) and the file.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const TlsFiles& tls);

// The tokens of --auth_token_file: one a line, blank lines and # comments ignored.
absl::StatusOr<std::vector<std::string>> ReadTokenFile(const std::string& path);

// Equal contents, in time that depends only on the lengths' maximum, not on where they differ.
bool ConstantTimeEquals(absl::string_view a, absl::string_view b);

// OK when no tokens are configured, or the call carries "authorization: Bearer <token>" with
// one of them; UNAUTHENTICATED otherwise. Every token is compared, whatever matches.
grpc::Status Authorize(const grpc::ServerContextBase& context,
                       const std::vector<std::string>& tokens);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_AUTH_H_
