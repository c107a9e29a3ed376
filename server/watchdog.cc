#include "server/watchdog.h"

#include <algorithm>
#include <chrono>

#include "absl/time/clock.h"

namespace smoothd::server {
namespace {

int64_t NowNs() { return absl::GetCurrentTimeNanos(); }

}  // namespace

Watchdog::Watchdog(absl::Duration idle_timeout) : idle_timeout_(idle_timeout) {
  if (enabled()) thread_ = std::thread([this] { Run(); });
}

Watchdog::~Watchdog() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool Watchdog::enabled() const {
  return idle_timeout_ > absl::ZeroDuration() && idle_timeout_ != absl::InfiniteDuration();
}

void Watchdog::Run() {
  // Checks a few times per timeout: a stalled call ends between 1 and 1.25 timeouts idle.
  const auto period = std::chrono::nanoseconds(
      std::max<int64_t>(absl::ToInt64Nanoseconds(idle_timeout_) / 4, 1'000'000));
  const int64_t limit = absl::ToInt64Nanoseconds(idle_timeout_);
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    wake_.wait_for(lock, period);
    const int64_t now = NowNs();
    for (Entry& e : entries_) {
      if (!e.timed_out.load() && now - e.last_progress_ns.load() > limit) {
        e.timed_out.store(true);
        e.context->TryCancel();
      }
    }
  }
}

Watchdog::Watch::Watch(Watchdog& dog, grpc::ServerContextBase* context) : dog_(dog) {
  if (!dog_.enabled()) return;
  std::lock_guard<std::mutex> lock(dog_.mu_);
  entry_ = dog_.entries_.emplace(dog_.entries_.end(), context, NowNs());
  active_ = true;
}

Watchdog::Watch::~Watch() {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(dog_.mu_);
  dog_.entries_.erase(entry_);
}

void Watchdog::Watch::Progress() {
  if (active_) entry_->last_progress_ns.store(NowNs());
}

bool Watchdog::Watch::timed_out() const { return active_ && entry_->timed_out.load(); }

}  // namespace smoothd::server
