// A progress bar on stderr, drawn only when stderr is a terminal.
#ifndef SMOOTHD_CLIENT_PROGRESS_H_
#define SMOOTHD_CLIENT_PROGRESS_H_

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace smoothd::client {

class Progress {
 public:
  Progress(std::string label, int64_t total)
      : label_(std::move(label)), total_(total > 0 ? total : 1), enabled_(isatty(2) == 1) {}
  ~Progress() { Done(); }

  void Update(int64_t done) {
    if (!enabled_) return;
    const int percent = static_cast<int>(100 * done / total_);
    if (percent == last_) return;
    last_ = percent;
    const int filled = percent * 30 / 100;
    std::fprintf(stderr, "\r%s [%s%s] %3d%%", label_.c_str(), std::string(filled, '#').c_str(),
                 std::string(30 - filled, ' ').c_str(), percent);
    std::fflush(stderr);
  }
  // Erases the bar, so that a line can be printed; the next Update draws it again.
  void Clear() {
    if (enabled_ && last_ >= 0)
      std::fprintf(stderr, "\r%*s\r", static_cast<int>(label_.size()) + 40, "");
    last_ = -1;
  }
  void Done() {
    Clear();
    enabled_ = false;
  }

 private:
  std::string label_;
  int64_t total_;
  bool enabled_;
  int last_ = -1;
};

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_PROGRESS_H_
