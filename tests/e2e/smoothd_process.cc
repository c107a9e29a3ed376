#include "tests/e2e/smoothd_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace smoothd::e2e {
namespace {

using Clock = std::chrono::steady_clock;

// fork + exec with the child's stdout and stderr sent to the given descriptors. Everything the
// child runs between fork and exec is async-signal-safe (the test process has threads).
pid_t Spawn(const std::string& binary, const std::vector<std::string>& args, int stdout_fd,
            int stderr_fd) {
  std::vector<std::string> storage = {binary};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;  // The parent, or -1.
  // The child dies with the test, even if the test itself is killed.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(127);
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  dup2(stdout_fd, STDOUT_FILENO);
  dup2(stderr_fd, STDERR_FILENO);
  execv(binary.c_str(), argv.data());
  _exit(127);
}

// Waits for `pid` until `deadline`; true (and its status) once it has exited.
bool ReapBy(pid_t pid, Clock::time_point deadline, int& status) {
  while (true) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return true;
    if (r < 0 && errno != EINTR) return true;  // Not our child any more: nothing to wait for.
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

std::optional<int> ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return std::nullopt;
}

}  // namespace

RunResult RunToCompletion(const std::string& binary, const std::vector<std::string>& args,
                          std::chrono::milliseconds timeout) {
  RunResult result;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return result;
  const pid_t pid = Spawn(binary, args, fds[1], fds[1]);
  close(fds[1]);
  if (pid < 0) {
    close(fds[0]);
    return result;
  }
  const Clock::time_point deadline = Clock::now() + timeout;
  char buffer[4096];
  while (Clock::now() < deadline) {
    pollfd p{fds[0], POLLIN, 0};
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (poll(&p, 1, static_cast<int>(std::max<int64_t>(1, left.count()))) <= 0) continue;
    const ssize_t n = read(fds[0], buffer, sizeof buffer);
    if (n <= 0) break;  // EOF: the child closed its output (it has exited).
    result.output.append(buffer, static_cast<size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  if (!ReapBy(pid, deadline, status)) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    return result;
  }
  result.exit_code = ExitCode(status);
  return result;
}

std::unique_ptr<SmoothdProcess> SmoothdProcess::Start(const std::string& binary,
                                                      const std::vector<std::string>& args) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    std::perror("pipe2");
    return nullptr;
  }
  const int devnull = open("/dev/null", O_WRONLY | O_CLOEXEC);
  const pid_t pid = Spawn(binary, args, devnull, fds[1]);
  close(devnull);
  close(fds[1]);
  if (pid < 0) {
    std::perror("fork");
    close(fds[0]);
    return nullptr;
  }
  return std::unique_ptr<SmoothdProcess>(new SmoothdProcess(pid, fds[0]));
}

SmoothdProcess::SmoothdProcess(pid_t pid, int stderr_fd) : pid_(pid), stderr_fd_(stderr_fd) {
  reader_ = std::thread([this] { ReadStderr(); });
}

SmoothdProcess::~SmoothdProcess() {
  if (!reaped_) {
    kill(pid_, SIGKILL);
    waitpid(pid_, &wait_status_, 0);
  }
  reader_.join();  // The pipe is at EOF once the child is gone.
  close(stderr_fd_);
}

void SmoothdProcess::ReadStderr() {
  std::string pending;
  char buffer[4096];
  while (true) {
    const ssize_t n = read(stderr_fd_, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    pending.append(buffer, static_cast<size_t>(n));
    size_t newline;
    while ((newline = pending.find('\n')) != std::string::npos) {
      std::lock_guard<std::mutex> lock(mu_);
      lines_.push_back(pending.substr(0, newline));
      pending.erase(0, newline + 1);
      changed_.notify_all();
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (!pending.empty()) lines_.push_back(pending);
  eof_ = true;
  changed_.notify_all();
}

std::optional<std::string> SmoothdProcess::WaitForLine(
    const std::function<bool(const std::string&)>& match, std::chrono::milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  std::unique_lock<std::mutex> lock(mu_);
  size_t seen = 0;
  while (true) {
    for (; seen < lines_.size(); ++seen) {
      if (match(lines_[seen])) return lines_[seen];
    }
    if (eof_) return std::nullopt;
    if (changed_.wait_until(lock, deadline) == std::cv_status::timeout) {
      for (; seen < lines_.size(); ++seen) {
        if (match(lines_[seen])) return lines_[seen];
      }
      return std::nullopt;
    }
  }
}

std::vector<std::string> SmoothdProcess::Lines() const {
  std::lock_guard<std::mutex> lock(mu_);
  return lines_;
}

void SmoothdProcess::Signal(int signal) const {
  if (!reaped_) kill(pid_, signal);
}

std::optional<int> SmoothdProcess::WaitForExit(std::chrono::milliseconds timeout) {
  if (!reaped_) {
    if (!ReapBy(pid_, Clock::now() + timeout, wait_status_)) return std::nullopt;
    reaped_ = true;
  }
  return ExitCode(wait_status_);
}

}  // namespace smoothd::e2e
