// Ends calls that make no progress: a stream with no request received nor response written for
// longer than the idle timeout is cancelled, so that a client that stalls (or never reads)
// cannot hold a server thread and its buffers forever.
#ifndef SMOOTHD_SERVER_WATCHDOG_H_
#define SMOOTHD_SERVER_WATCHDOG_H_

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <list>
#include <mutex>
#include <thread>

#include "absl/time/time.h"
#include "grpcpp/server_context.h"

namespace smoothd::server {

class Watchdog {
 private:
  struct Entry {
    Entry(grpc::ServerContextBase* c, int64_t now) : context(c), last_progress_ns(now) {}
    grpc::ServerContextBase* context;
    std::atomic<int64_t> last_progress_ns;
    std::atomic<bool> timed_out{false};
  };

 public:
  // No timeout when `idle_timeout` is zero or infinite (then a Watch does nothing).
  explicit Watchdog(absl::Duration idle_timeout);
  ~Watchdog();
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  absl::Duration idle_timeout() const { return idle_timeout_; }

  // Watches one call until it goes away.
  class Watch {
   public:
    Watch(Watchdog& dog, grpc::ServerContextBase* context);
    ~Watch();
    Watch(const Watch&) = delete;
    Watch& operator=(const Watch&) = delete;
    void Progress();         // A request was read or a response written.
    bool timed_out() const;  // The watchdog cancelled the call.

   private:
    Watchdog& dog_;
    std::list<Entry>::iterator entry_;
    bool active_ = false;
  };

 private:
  void Run();
  bool enabled() const;

  const absl::Duration idle_timeout_;
  std::mutex mu_;
  std::condition_variable wake_;
  std::list<Entry> entries_;  // Guarded by mu_ (the atomics inside are not).
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_WATCHDOG_H_
