#include "tests/reliability/smoothd_child.h"

#include <dirent.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "google/protobuf/struct.pb.h"
#include "google/protobuf/util/json_util.h"
#include "gtest/gtest.h"

#ifndef SMOOTHD_BINARY
#error \
    "SMOOTHD_BINARY must be the path of the smoothd executable (tests/reliability/CMakeLists.txt)"
#endif

namespace smoothd::reliability {
namespace {

using Clock = std::chrono::steady_clock;

std::optional<google::protobuf::Struct> ParseJson(const std::string& line) {
  if (line.empty() || line.front() != '{') return std::nullopt;
  google::protobuf::Struct json;
  if (!google::protobuf::util::JsonStringToMessage(line, &json).ok()) return std::nullopt;
  return json;
}

const google::protobuf::Value& Field(const google::protobuf::Struct& json,
                                     const std::string& name) {
  static const google::protobuf::Value* missing = new google::protobuf::Value;
  auto it = json.fields().find(name);
  return it == json.fields().end() ? *missing : it->second;
}

// The pids whose parent is this process (from /proc/PID/stat: "pid (comm) state ppid ...").
// SmoothdProcess does not expose its child's pid; the child started is the one new here.
std::set<pid_t> ChildPids() {
  std::set<pid_t> children;
  const pid_t self = getpid();
  DIR* proc = opendir("/proc");
  if (proc == nullptr) return children;
  while (dirent* entry = readdir(proc)) {
    char* end = nullptr;
    const long pid = std::strtol(entry->d_name, &end, 10);
    if (end == entry->d_name || *end != '\0') continue;
    std::ifstream stat("/proc/" + std::string(entry->d_name) + "/stat");
    std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    const size_t paren = text.rfind(')');
    if (paren == std::string::npos) continue;
    std::istringstream rest(text.substr(paren + 1));
    std::string state;
    long ppid = 0;
    if (rest >> state >> ppid && ppid == self) children.insert(static_cast<pid_t>(pid));
  }
  closedir(proc);
  return children;
}

}  // namespace

std::optional<RpcLine> ParseRpcLine(const std::string& line) {
  std::optional<google::protobuf::Struct> json = ParseJson(line);
  if (!json.has_value() || Field(*json, "event").string_value() != "rpc") return std::nullopt;
  RpcLine rpc;
  rpc.method = Field(*json, "method").string_value();
  rpc.status = Field(*json, "status").string_value();
  rpc.message = Field(*json, "message").string_value();
  rpc.frames = static_cast<int64_t>(Field(*json, "frames").number_value());
  rpc.channels = static_cast<int64_t>(Field(*json, "channels").number_value());
  rpc.duration_ms = Field(*json, "duration_ms").number_value();
  return rpc;
}

std::unique_ptr<SmoothdChild> SmoothdChild::Start(const std::vector<std::string>& flags,
                                                  const std::vector<std::string>& environment) {
  std::vector<std::string> args = environment;
  if (!environment.empty()) args.push_back(SMOOTHD_BINARY);
  args.push_back("--listen=127.0.0.1:0");
  args.insert(args.end(), flags.begin(), flags.end());
  const std::set<pid_t> before = ChildPids();
  std::unique_ptr<SmoothdChild> child(new SmoothdChild);
  child->process_ = e2e::SmoothdProcess::Start(
      environment.empty() ? std::string(SMOOTHD_BINARY) : std::string("/usr/bin/env"), args);
  if (child->process_ == nullptr) {
    ADD_FAILURE() << "could not start " << SMOOTHD_BINARY;
    return nullptr;
  }
  std::vector<pid_t> fresh;
  for (pid_t pid : ChildPids()) {
    if (!before.contains(pid)) fresh.push_back(pid);
  }
  if (fresh.size() != 1) {
    ADD_FAILURE() << "expected one new child process, found " << fresh.size();
    return nullptr;
  }
  child->pid_ = fresh[0];
  std::optional<std::string> listening = child->process_->WaitForLine(
      [](const std::string& line) {
        std::optional<google::protobuf::Struct> json = ParseJson(line);
        return json.has_value() && Field(*json, "event").string_value() == "listening";
      },
      std::chrono::seconds(10));
  if (!listening.has_value()) {
    ADD_FAILURE() << "no \"listening\" line within 10 s; stderr:\n" << child->Tail();
    return nullptr;
  }
  child->port_ = static_cast<int>(Field(*ParseJson(*listening), "port").number_value());
  if (child->port_ <= 0) {
    ADD_FAILURE() << "no port in " << *listening;
    return nullptr;
  }
  return child;
}

std::shared_ptr<grpc::Channel> SmoothdChild::NewChannel(int connection) const {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  // A local subchannel pool and an argument of its own: one TCP connection per `connection`.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetInt("smoothd.test.connection", connection);
  return grpc::CreateCustomChannel(address(), grpc::InsecureChannelCredentials(), args);
}

int64_t SmoothdChild::RssKb() const {
  if (process_->exited()) return -1;
  return ReadRssKb(pid_);
}

std::vector<RpcLine> SmoothdChild::RpcLines() const {
  std::vector<RpcLine> out;
  for (const std::string& line : process_->Lines()) {
    if (std::optional<RpcLine> rpc = ParseRpcLine(line)) out.push_back(*std::move(rpc));
  }
  return out;
}

std::vector<RpcLine> SmoothdChild::RpcLinesOnceThereAre(size_t count,
                                                        std::chrono::milliseconds timeout) const {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  std::vector<RpcLine> lines = RpcLines();
  while (lines.size() < count && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    lines = RpcLines();
  }
  return lines;
}

std::optional<RpcLine> SmoothdChild::WaitForRpc(const std::function<bool(const RpcLine&)>& match,
                                                std::chrono::milliseconds timeout) {
  std::optional<std::string> line = process_->WaitForLine(
      [&](const std::string& l) {
        std::optional<RpcLine> rpc = ParseRpcLine(l);
        return rpc.has_value() && match(*rpc);
      },
      timeout);
  if (!line.has_value()) return std::nullopt;
  return ParseRpcLine(*line);
}

std::string SmoothdChild::Tail(size_t lines) const {
  const std::vector<std::string> all = process_->Lines();
  std::string out;
  for (size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) {
    out += all[i] + "\n";
  }
  return out;
}

int64_t ReadRssKb(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::strtoll(line.c_str() + 6, nullptr, 10);
  }
  return -1;
}

RssSampler::RssSampler(pid_t pid, std::chrono::milliseconds period) : pid_(pid) {
  thread_ = std::thread([this, period] {
    const Clock::time_point start = Clock::now();
    for (Clock::time_point next = start; !stop_.load();) {
      const int64_t rss = ReadRssKb(pid_);
      {
        std::lock_guard<std::mutex> lock(mu_);
        samples_.push_back({std::chrono::duration<double>(Clock::now() - start).count(), rss});
      }
      next += period;
      while (!stop_.load() && Clock::now() < next) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
  });
}

void RssSampler::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

std::vector<RssSampler::Sample> RssSampler::samples() const {
  std::lock_guard<std::mutex> lock(mu_);
  return samples_;
}

int64_t MedianRssKb(const std::vector<RssSampler::Sample>& samples, double from, double to) {
  std::vector<int64_t> in_window;
  for (const RssSampler::Sample& s : samples) {
    if (s.seconds >= from && s.seconds < to) in_window.push_back(s.rss_kb);
  }
  if (in_window.empty()) return -1;
  const auto middle = in_window.begin() + static_cast<std::ptrdiff_t>(in_window.size() / 2);
  std::nth_element(in_window.begin(), middle, in_window.end());
  return *middle;
}

int64_t WaitForRss(pid_t pid, const std::function<bool(int64_t)>& done,
                   std::chrono::milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  int64_t rss = ReadRssKb(pid);
  while (!done(rss) && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    rss = ReadRssKb(pid);
  }
  return rss;
}

}  // namespace smoothd::reliability
