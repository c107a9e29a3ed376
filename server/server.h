// A running smoothd: the service, health and reflection on one listening port. Used by the
// binary (main.cc) and by the in-process tests.
#ifndef SMOOTHD_SERVER_SERVER_H_
#define SMOOTHD_SERVER_SERVER_H_

#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "grpcpp/grpcpp.h"
#include "server/auth.h"
#include "server/limits.h"
#include "server/service.h"

namespace smoothd::server {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";  // Port 0 picks a free one.
  int threads = 0;  // Most threads serving calls (each open stream holds one); 0 = default.
  ServerLimits limits;
  bool log_rpcs = true;
  TlsFiles tls;                     // Plaintext when empty.
  std::vector<std::string> tokens;  // Bearer tokens accepted; none = no token needed.
  // Prometheus metrics served at http://<metrics_listen>/metrics; empty = none.
  std::string metrics_listen;
  // A connection older than this is sent GOAWAY, so that the client reconnects (and may reach
  // a replica added since); its calls under way get `max_connection_age_grace` to finish.
  // Infinite = never.
  absl::Duration max_connection_age = absl::InfiniteDuration();
  absl::Duration max_connection_age_grace = absl::InfiniteDuration();
  bool channelz = false;  // The grpc.channelz.v1 service, for grpcdebug and the like.
};

class SmoothdServer {
 public:
  static absl::StatusOr<std::unique_ptr<SmoothdServer>> Start(const ServerOptions& options);

  int port() const { return port_; }
  std::string address() const;                                     // host:port as listened on.
  int metrics_port() const { return service_->metrics().port(); }  // 0 = not served.

  // Graceful stop: health NOT_SERVING, new SmoothClip and StreamFilter calls refused
  // (UNAVAILABLE), those under way given until `drain_timeout` to finish; then everything
  // still open (theirs past the deadline, health watches) is cancelled and the port closed.
  // Returns once every call has ended.
  // `on_draining` runs once health says NOT_SERVING and new streams are refused.
  void Shutdown(absl::Duration drain_timeout, const std::function<void()>& on_draining = nullptr);

  SmoothdService& service() { return *service_; }

 private:
  SmoothdServer() = default;

  std::unique_ptr<SmoothdService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::string host_;
  int port_ = 0;
};

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_SERVER_H_
