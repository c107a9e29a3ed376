// smoothd_load: a load generator for a running smoothd (or one it starts itself). N concurrent
// SmoothClip or StreamFilter calls for a bounded time and/or count; reports throughput, latency
// percentiles and errors by status code. The none filter on the same path is the transport
// floor; --compare runs none and the given filter back to back (alternating with --repeat) and
// prints their ratios. See docs/performance.md ("The service under load").
//
//   smoothd_load --spawn=build/server/smoothd --rpc=clip --filter=bspline --compare
//   smoothd_load --server=127.0.0.1:50051 --rpc=stream --filter=kalman --mode=pipelined
//
// What is measured: requests are built once, before the clock starts, and reused (only the
// sequence number of a StreamFrames changes); gRPC still serializes each message inside
// Write(), so that cost is in the numbers, as it is for every real client. Times are
// steady_clock. The channel has no retry policy, so that every failure is counted.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <semaphore>
#include <string>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/time/time.h"
#include "grpcpp/grpcpp.h"
#include "proto/wire_samples.h"
#include "smoothd/v1/smoothd.grpc.pb.h"

ABSL_FLAG(std::string, server, "", "host:port of a running smoothd.");
ABSL_FLAG(std::string, spawn, "",
          "Path to a smoothd binary to start on a free loopback port (and stop afterwards) "
          "instead of --server.");
ABSL_FLAG(std::string, spawn_args, "", "Extra flags for the spawned smoothd, space-separated.");
ABSL_FLAG(std::string, rpc, "clip", "clip (SmoothClip) or stream (StreamFilter).");
ABSL_FLAG(std::string, filter, "none", "none, moving_average, bspline (clip only) or kalman.");
ABSL_FLAG(int64_t, control_points, 0, "bspline: control points per channel (0: per second).");
ABSL_FLAG(double, control_points_per_second, 12.0,
          "bspline, when --control_points = 0: 12/s at 120 Hz is frames / 10, as core_bench.");
ABSL_FLAG(int32_t, window, 0, "moving_average window (0: the server's default).");
ABSL_FLAG(int32_t, channels, 132, "Channels a frame (132: a CMU clip's BVH channels).");
ABSL_FLAG(int64_t, frames, 100000, "Frames of a clip, or frames sent on one stream.");
ABSL_FLAG(double, frame_rate, 120.0, "Frames per second of the synthetic signal.");
ABSL_FLAG(int64_t, chunk_frames, 0,
          "clip: frames per FrameChunk request (0: about 1 MiB of samples, as smoothctl).");
ABSL_FLAG(std::string, wire, "f64",
          "How samples travel, both ways: f64 or f32 (raw little-endian bytes) or double "
          "(the repeated double fields).");
ABSL_FLAG(int32_t, response_chunk_frames, 0, "clip: header.response_chunk_frames (0: server).");
ABSL_FLAG(bool, declare_frame_count, true,
          "clip: set header.frame_count (lets the server fit B-splines as chunks arrive).");
ABSL_FLAG(int64_t, frames_per_request, 1, "stream: frames in each StreamFrames request.");
ABSL_FLAG(std::string, mode, "pingpong",
          "stream: pingpong (one request in flight) or pipelined (up to --window_requests).");
ABSL_FLAG(bool, clip_read_concurrently, false,
          "clip: read the responses on a second thread while the chunks are written (else after "
          "the last write, as smoothctl and the C++ clients do); the half-close to first "
          "response phase is then 0 when the first came before the half-close.");
ABSL_FLAG(int32_t, window_requests, 256, "stream, pipelined: most requests in flight a stream.");
ABSL_FLAG(double, rate, 0,
          "stream: requests a second on each stream, paced (e.g. 120, a mocap frame rate); 0 = "
          "as fast as the answers come (pingpong) or the window allows (pipelined).");
ABSL_FLAG(int32_t, concurrency, 1, "Calls under way at once (one client thread each).");
ABSL_FLAG(int32_t, connections, 1, "TCP connections the calls are spread over.");
ABSL_FLAG(absl::Duration, duration, absl::ZeroDuration(),
          "Stop starting calls (and end streams) after this long; 0 with --count 0 means 10s.");
ABSL_FLAG(int64_t, count, 0, "Calls (clips, or streams) in all; 0 = bounded by --duration only.");
ABSL_FLAG(absl::Duration, warmup, absl::Seconds(1),
          "The same load, not measured, before each measured run.");
ABSL_FLAG(bool, compare, false, "Run filter none and then --filter, and print the ratios.");
ABSL_FLAG(double, max_none_ratio, 0,
          "With --compare: exit 1 when a call of filter none takes more than this times a "
          "call of --filter (0: no check). The transport floor must stay a floor: a regression "
          "that makes moving a clip cost more than smoothing it fails here, as a ratio of two "
          "runs side by side, not an absolute time.");
ABSL_FLAG(int32_t, repeat, 1,
          "Runs of each configuration (alternating with --compare); the "
          "report gives each run and the median.");
ABSL_FLAG(bool, quick, false,
          "CI smoke: 8 channels, 2000 frames, 2 calls at once, ~1 s; exits 1 on any error.");
ABSL_FLAG(bool, json, false, "Print one JSON object instead of the text report.");
ABSL_FLAG(int64_t, max_errors, 0, "Exit 1 when more calls than this fail.");

namespace smoothd::bench {
namespace {

using Clock = std::chrono::steady_clock;

int64_t Nanos(Clock::duration d) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
}

// ---------------------------------------------------------------------------------------------
// A smoothd started by this tool: its stderr is drained by a thread (the server must never
// block on a full pipe), its port taken from the JSON "listening" event.

class SpawnedServer {
 public:
  static std::unique_ptr<SpawnedServer> Start(const std::string& binary,
                                              const std::string& extra_args) {
    std::vector<std::string> storage = {binary, "--listen=127.0.0.1:0"};
    for (absl::string_view a : absl::StrSplit(extra_args, ' ', absl::SkipEmpty())) {
      storage.emplace_back(a);
    }
    std::vector<char*> argv;
    for (std::string& s : storage) argv.push_back(s.data());
    argv.push_back(nullptr);
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) return nullptr;
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);  // Never outlive the load tool.
      if (getppid() != parent) _exit(127);
      dup2(fds[1], STDERR_FILENO);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
    close(fds[1]);
    if (pid < 0) {
      close(fds[0]);
      return nullptr;
    }
    std::unique_ptr<SpawnedServer> s(new SpawnedServer(pid, fds[0]));
    std::unique_lock<std::mutex> lock(s->mu_);
    s->changed_.wait_for(lock, std::chrono::seconds(10), [&] { return s->port_ > 0 || s->eof_; });
    if (s->port_ <= 0) {
      std::fprintf(stderr, "smoothd_load: %s logged no \"listening\" event:\n%s\n", binary.c_str(),
                   s->tail_.c_str());
      return nullptr;
    }
    return s;
  }

  ~SpawnedServer() {
    if (!reaped_) Stop();
    reader_.join();
    close(fd_);
  }

  int port() const { return port_; }

  // Whether it is still running; if not, how it ended.
  std::optional<std::string> Died() {
    if (reaped_) return Describe();
    if (waitpid(pid_, &status_, WNOHANG) != pid_) return std::nullopt;
    reaped_ = true;
    return Describe();
  }

  // SIGTERM (a graceful drain), then SIGKILL after 40 s. How it ended, and the last lines logged.
  std::string Stop() {
    if (!reaped_) {
      kill(pid_, SIGTERM);
      const Clock::time_point deadline = Clock::now() + std::chrono::seconds(40);
      while (waitpid(pid_, &status_, WNOHANG) != pid_) {
        if (Clock::now() > deadline) {
          kill(pid_, SIGKILL);
          waitpid(pid_, &status_, 0);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      reaped_ = true;
    }
    return Describe();
  }

  std::string Tail() {
    std::lock_guard<std::mutex> lock(mu_);
    return tail_;
  }

 private:
  SpawnedServer(pid_t pid, int fd) : pid_(pid), fd_(fd) {
    reader_ = std::thread([this] { Read(); });
  }

  std::string Describe() const {
    if (WIFEXITED(status_)) return absl::StrCat("exited with code ", WEXITSTATUS(status_));
    if (WIFSIGNALED(status_)) return absl::StrCat("killed by signal ", WTERMSIG(status_));
    return "ended";
  }

  void Read() {
    std::string pending;
    char buffer[4096];
    while (true) {
      const ssize_t n = read(fd_, buffer, sizeof buffer);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      pending.append(buffer, static_cast<size_t>(n));
      size_t newline;
      while ((newline = pending.find('\n')) != std::string::npos) {
        std::string line = pending.substr(0, newline);
        pending.erase(0, newline + 1);
        std::lock_guard<std::mutex> lock(mu_);
        // Keep the events and failed calls (the last few), not every successful call's line.
        if (line.find("\"status\":\"OK\"") == std::string::npos) {
          tail_ += line + "\n";
          if (tail_.size() > 8192) tail_.erase(0, tail_.size() - 8192);
        }
        if (port_ == 0 && line.find("\"event\":\"listening\"") != std::string::npos) {
          const size_t at = line.find("\"port\":");
          int port = 0;
          if (at != std::string::npos &&
              absl::SimpleAtoi(line.substr(at + 7, line.find_first_of(",}", at) - at - 7), &port)) {
            port_ = port;
          }
          changed_.notify_all();
        }
      }
    }
    std::lock_guard<std::mutex> lock(mu_);
    eof_ = true;
    changed_.notify_all();
  }

  const pid_t pid_;
  const int fd_;
  bool reaped_ = false;
  int status_ = 0;
  std::thread reader_;
  std::mutex mu_;
  std::condition_variable changed_;
  int port_ = 0;      // Guarded by mu_.
  bool eof_ = false;  // Guarded by mu_.
  std::string tail_;  // Guarded by mu_.
};

// ---------------------------------------------------------------------------------------------
// The load

struct Load {
  std::string rpc, filter, mode;
  int channels = 0;
  int64_t frames = 0, chunk_frames = 0, frames_per_request = 0, count = 0;
  int concurrency = 0, connections = 0, window_requests = 0;
  double rate = 0;
  absl::Duration duration, warmup;
  v1::SampleEncoding encoding = v1::SAMPLE_ENCODING_FLOAT64_LE;  // --wire.
  bool clip_read_concurrently = false;
};

// What the workers saw; merged after a run.
struct Tally {
  int64_t calls = 0, failed = 0, requests = 0, frames = 0, bytes_out = 0, bytes_in = 0;
  std::vector<int64_t> latency_ns;  // Per call (clip) or per request round trip (stream).
  std::vector<int64_t> upload_ns, first_response_ns, download_ns;  // clip: per call.
  std::map<std::string, int64_t> errors;                           // Status code name: calls.
  std::map<std::string, std::string> first_message;

  void Fail(grpc::StatusCode code, const std::string& message) {
    static constexpr const char* kNames[] = {"OK",
                                             "CANCELLED",
                                             "UNKNOWN",
                                             "INVALID_ARGUMENT",
                                             "DEADLINE_EXCEEDED",
                                             "NOT_FOUND",
                                             "ALREADY_EXISTS",
                                             "PERMISSION_DENIED",
                                             "RESOURCE_EXHAUSTED",
                                             "FAILED_PRECONDITION",
                                             "ABORTED",
                                             "OUT_OF_RANGE",
                                             "UNIMPLEMENTED",
                                             "INTERNAL",
                                             "UNAVAILABLE",
                                             "DATA_LOSS",
                                             "UNAUTHENTICATED"};
    const int c = static_cast<int>(code);
    const std::string name = c >= 0 && c <= 16 ? kNames[c] : absl::StrCat("CODE_", c);
    ++failed;
    ++errors[name];
    first_message.emplace(name, message);
  }
  void Merge(Tally&& o) {
    calls += o.calls, failed += o.failed, requests += o.requests, frames += o.frames;
    bytes_out += o.bytes_out, bytes_in += o.bytes_in;
    latency_ns.insert(latency_ns.end(), o.latency_ns.begin(), o.latency_ns.end());
    upload_ns.insert(upload_ns.end(), o.upload_ns.begin(), o.upload_ns.end());
    first_response_ns.insert(first_response_ns.end(), o.first_response_ns.begin(),
                             o.first_response_ns.end());
    download_ns.insert(download_ns.end(), o.download_ns.begin(), o.download_ns.end());
    for (auto& [k, v] : o.errors) errors[k] += v;
    for (auto& [k, v] : o.first_message) first_message.emplace(k, v);
  }
};

// Slow sinusoids plus noise, like joint angles in degrees (as bench/core_bench.cc).
std::vector<double> MakeSignal(int64_t frames, int channels) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<double> v(static_cast<size_t>(frames * channels));
  for (int64_t f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      v[static_cast<size_t>(f * channels + c)] =
          40.0 * std::sin(0.01 * static_cast<double>(f) * (1.0 + 0.1 * c)) + noise(rng);
    }
  }
  return v;
}

v1::FilterSpec MakeFilter(const std::string& name, bool streaming) {
  v1::FilterSpec spec;
  if (name == "none") {
    spec.mutable_none();
  } else if (name == "kalman") {
    spec.mutable_kalman();
  } else if (name == "moving_average") {
    v1::MovingAverage* ma = spec.mutable_moving_average();
    if (absl::GetFlag(FLAGS_window) > 0) ma->set_window(absl::GetFlag(FLAGS_window));
    if (streaming) ma->set_type(v1::WINDOW_TYPE_TRAILING);
  } else if (name == "bspline") {
    v1::BSpline* b = spec.mutable_bspline();
    if (absl::GetFlag(FLAGS_control_points) > 0) {
      b->set_control_points(absl::GetFlag(FLAGS_control_points));
    } else {
      b->set_control_points_per_second(absl::GetFlag(FLAGS_control_points_per_second));
    }
  }
  return spec;
}

template <typename Channels>
void AddChannels(int channels, Channels* out) {
  for (int c = 0; c < channels; ++c) {
    v1::Channel* ch = out->Add();
    ch->set_name(absl::StrCat("ch", c));
    ch->set_kind(c < 3 ? v1::CHANNEL_KIND_POSITION : v1::CHANNEL_KIND_ROTATION_DEGREES);
  }
}

// When the workers stop: after `count` calls claimed, or at `deadline`.
class Budget {
 public:
  Budget(int64_t count, std::optional<Clock::time_point> deadline)
      : count_(count), deadline_(deadline) {}
  bool Claim() {
    if (Expired()) return false;
    return count_ <= 0 || claimed_.fetch_add(1) < count_;
  }
  bool Expired() const { return deadline_.has_value() && Clock::now() >= *deadline_; }

 private:
  const int64_t count_;
  const std::optional<Clock::time_point> deadline_;
  std::atomic<int64_t> claimed_{0};
};

// The values a message carries, in whichever field they came.
int64_t ValuesIn(const google::protobuf::RepeatedField<double>& doubles, const std::string& raw,
                 int encoding) {
  if (raw.empty()) return doubles.size();
  return static_cast<int64_t>(raw.size()) /
         wire::ValueBytes(static_cast<v1::SampleEncoding>(encoding));
}

// SmoothClip: the header, the pre-built chunks, half-close, and every response read after the
// last write or, with `concurrently`, on a second thread while the chunks are written.
void ClipCall(v1::Smoothd::Stub& stub, const std::vector<v1::SmoothClipRequest>& requests,
              int64_t samples, int64_t value_bytes, bool concurrently, Tally& t) {
  grpc::ClientContext context;
  const Clock::time_point start = Clock::now();
  auto stream = stub.SmoothClip(&context);
  std::optional<Clock::time_point> first;
  int64_t received = 0;
  bool summary = false;
  auto read_all = [&] {
    v1::SmoothClipResponse response;
    while (stream->Read(&response)) {
      if (!first) first = Clock::now();
      if (response.has_summary())
        summary = true;
      else
        received += ValuesIn(response.frames().samples(), response.frames().raw_samples(),
                             response.frames().raw_encoding());
    }
  };
  std::thread reader;
  if (concurrently) reader = std::thread(read_all);
  bool writing = true;
  for (size_t i = 0; writing && i < requests.size(); ++i) writing = stream->Write(requests[i]);
  stream->WritesDone();
  const Clock::time_point sent = Clock::now();
  if (concurrently) {
    reader.join();
    if (first) first = std::max(*first, sent);  // Phases from the half-close, as below.
  } else {
    read_all();
  }
  const grpc::Status status = stream->Finish();
  const Clock::time_point end = Clock::now();
  ++t.calls;
  if (!status.ok()) return t.Fail(status.error_code(), status.error_message());
  if (received != samples || !summary) {
    return t.Fail(grpc::StatusCode::DATA_LOSS,
                  absl::StrFormat("client check: %d samples back for %d sent, summary %d", received,
                                  samples, summary));
  }
  t.frames += samples / requests[0].header().channels_size();
  t.bytes_out += samples * value_bytes;
  t.bytes_in += received * value_bytes;
  t.latency_ns.push_back(Nanos(end - start));
  t.upload_ns.push_back(Nanos(sent - start));
  t.first_response_ns.push_back(Nanos(first.value_or(end) - sent));
  t.download_ns.push_back(Nanos(end - first.value_or(end)));
}

// StreamFilter: the config, then `requests` StreamFrames (cycling through `ring`, only the
// sequence changes), one in flight (pingpong) or up to `window` (pipelined: a writer thread,
// this one reading), then half-close and read to the end (the StreamSummary). The stream also
// ends early at the budget's deadline.
void StreamCall(v1::Smoothd::Stub& stub, const v1::StreamFilterRequest& config,
                std::vector<v1::StreamFilterRequest>& ring, int64_t requests, bool pipelined,
                int window, double rate, double phase, const Budget& budget, Tally& t) {
  grpc::ClientContext context;
  const Clock::time_point begin = Clock::now();
  // Request i goes at begin + (i + phase) / rate: streams spread over the period, not in step.
  auto pace = [&](int64_t i) {
    if (rate > 0) {
      std::this_thread::sleep_until(begin + std::chrono::nanoseconds(static_cast<int64_t>(
                                                1e9 * (static_cast<double>(i) + phase) / rate)));
    }
  };
  auto stream = stub.StreamFilter(&context);
  ++t.calls;
  auto values_of = [](const v1::StreamFrames& f) {
    return ValuesIn(f.samples(), f.raw_samples(), f.raw_encoding());
  };
  const int64_t per_request = values_of(ring[0].frames());
  const int64_t frames_per = per_request / config.config().channels_size();
  int64_t answered = 0;
  bool summary = false;
  std::string problem;
  // A response in order, or the summary; anything else ends the call as DATA_LOSS.
  auto accept = [&](const v1::StreamFilterResponse& r) {
    if (r.has_summary()) {
      summary = true;
      return true;
    }
    if (summary || static_cast<int64_t>(r.frames().sequence()) != answered ||
        values_of(r.frames()) != per_request) {
      problem = absl::StrFormat("client check: response %d has sequence %d and %d samples",
                                answered, r.frames().sequence(), values_of(r.frames()));
      context.TryCancel();
      return false;
    }
    return true;
  };
  v1::StreamFilterResponse response;
  int64_t written = 0;
  if (!stream->Write(config)) {
    // Broken at once: Finish says why.
  } else if (!pipelined) {
    for (int64_t i = 0; i < requests && !budget.Expired(); ++i) {
      v1::StreamFilterRequest& request = ring[static_cast<size_t>(i) % ring.size()];
      request.mutable_frames()->set_sequence(static_cast<uint64_t>(i));
      pace(i);
      const Clock::time_point start = Clock::now();
      if (!stream->Write(request)) break;
      ++written;
      if (!stream->Read(&response) || !accept(response) || summary) break;
      t.latency_ns.push_back(Nanos(Clock::now() - start));
      ++answered;
    }
    stream->WritesDone();
  } else {
    std::vector<std::atomic<int64_t>> sent_at(static_cast<size_t>(window));
    std::counting_semaphore<> slots(window);
    std::atomic<bool> broken{false};
    std::thread writer([&] {
      for (int64_t i = 0; i < requests && !budget.Expired(); ++i) {
        while (!broken.load() && !slots.try_acquire_for(std::chrono::milliseconds(5))) {
        }
        if (broken.load()) break;
        pace(i);
        v1::StreamFilterRequest& request = ring[static_cast<size_t>(i) % ring.size()];
        request.mutable_frames()->set_sequence(static_cast<uint64_t>(i));
        sent_at[static_cast<size_t>(i % window)].store(Nanos(Clock::now().time_since_epoch()),
                                                       std::memory_order_release);
        if (!stream->Write(request)) break;
        ++written;
      }
      stream->WritesDone();
    });
    while (stream->Read(&response)) {
      if (!accept(response)) break;
      if (summary) continue;
      const int64_t sent =
          sent_at[static_cast<size_t>(answered % window)].load(std::memory_order_acquire);
      t.latency_ns.push_back(Nanos(Clock::now().time_since_epoch()) - sent);
      ++answered;
      slots.release();
    }
    broken.store(true);
    writer.join();
  }
  while (stream->Read(&response)) {  // The rest: the summary, or what a cancel leaves.
    if (problem.empty()) accept(response);
  }
  const grpc::Status status = stream->Finish();
  t.requests += answered;
  t.frames += answered * frames_per;
  t.bytes_out += answered * per_request * 8;
  t.bytes_in += answered * per_request * 8;
  if (!problem.empty()) return t.Fail(grpc::StatusCode::DATA_LOSS, problem);
  if (!status.ok()) return t.Fail(status.error_code(), status.error_message());
  if (!summary || answered != written) {
    t.Fail(grpc::StatusCode::DATA_LOSS,
           absl::StrFormat("client check: %d answers to %d requests, summary %d", answered, written,
                           summary));
  }
}

std::shared_ptr<grpc::Channel> NewChannel(const std::string& target) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // Its own TCP connection.
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 0);
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
}

struct Result {
  std::string filter;
  Tally tally;
  double seconds = 0;
};

Result RunOnce(const Load& load, const std::string& filter,
               const std::vector<std::shared_ptr<grpc::Channel>>& channels) {
  const bool clip = load.rpc == "clip";
  // Everything the calls send, built before the clock starts.
  std::vector<v1::SmoothClipRequest> clip_requests;
  v1::StreamFilterRequest config;
  std::vector<v1::StreamFilterRequest> ring;
  if (clip) {
    const std::vector<double> signal = MakeSignal(load.frames, load.channels);
    v1::SmoothClipRequest header;
    v1::ClipHeader* h = header.mutable_header();
    AddChannels(load.channels, h->mutable_channels());
    h->set_frame_rate(absl::GetFlag(FLAGS_frame_rate));
    if (absl::GetFlag(FLAGS_declare_frame_count)) h->set_frame_count(load.frames);
    *h->mutable_filter() = MakeFilter(filter, false);
    h->set_response_chunk_frames(absl::GetFlag(FLAGS_response_chunk_frames));
    clip_requests.push_back(std::move(header));
    h->set_response_encoding(load.encoding);
    for (int64_t f = 0; f < load.frames; f += load.chunk_frames) {
      const int64_t n = std::min(load.chunk_frames, load.frames - f);
      v1::SmoothClipRequest r;
      v1::FrameChunk* chunk = r.mutable_frames();
      if (load.encoding != v1::SAMPLE_ENCODING_REPEATED_DOUBLE) {
        chunk->set_raw_encoding(load.encoding);
      }
      wire::WriteSamples(absl::MakeConstSpan(signal).subspan(f * load.channels, n * load.channels),
                         load.encoding, {chunk->mutable_samples(), chunk->mutable_raw_samples()});
      clip_requests.push_back(std::move(r));
    }
  } else {
    v1::StreamConfig* c = config.mutable_config();
    AddChannels(load.channels, c->mutable_channels());
    c->set_frame_rate(absl::GetFlag(FLAGS_frame_rate));
    *c->mutable_filter() = MakeFilter(filter, true);
    const int64_t distinct = 64;  // Requests in the ring; the signal repeats after these.
    const std::vector<double> signal =
        MakeSignal(distinct * load.frames_per_request, load.channels);
    const int64_t width = load.frames_per_request * load.channels;
    for (int64_t i = 0; i < distinct; ++i) {
      v1::StreamFilterRequest r;
      v1::StreamFrames* frames = r.mutable_frames();
      if (load.encoding != v1::SAMPLE_ENCODING_REPEATED_DOUBLE) {
        frames->set_raw_encoding(load.encoding);
      }
      wire::WriteSamples(absl::MakeConstSpan(signal).subspan(i * width, width), load.encoding,
                         {frames->mutable_samples(), frames->mutable_raw_samples()});
      ring.push_back(std::move(r));
    }
  }
  const int64_t requests = std::max<int64_t>(1, load.frames / load.frames_per_request);
  const bool pipelined = load.mode == "pipelined";

  auto run = [&](absl::Duration duration, int64_t count, Tally* out) {
    std::optional<Clock::time_point> deadline;
    if (duration > absl::ZeroDuration()) {
      deadline = Clock::now() + std::chrono::nanoseconds(absl::ToInt64Nanoseconds(duration));
    }
    Budget budget(count, deadline);
    std::vector<Tally> tallies(static_cast<size_t>(load.concurrency));
    std::vector<std::thread> workers;
    const Clock::time_point start = Clock::now();
    for (int w = 0; w < load.concurrency; ++w) {
      workers.emplace_back([&, w] {
        auto stub = v1::Smoothd::NewStub(channels[static_cast<size_t>(w) % channels.size()]);
        std::vector<v1::StreamFilterRequest> mine = ring;  // Its own sequence numbers.
        Tally& t = tallies[static_cast<size_t>(w)];
        while (budget.Claim()) {
          if (clip) {
            ClipCall(*stub, clip_requests, load.frames * load.channels,
                     wire::ValueBytes(load.encoding), load.clip_read_concurrently, t);
          } else {
            StreamCall(*stub, config, mine, requests, pipelined, load.window_requests, load.rate,
                       static_cast<double>(w) / load.concurrency, budget, t);
          }
        }
      });
    }
    for (std::thread& w : workers) w.join();
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    if (out != nullptr) {
      for (Tally& t : tallies) out->Merge(std::move(t));
    }
    return seconds;
  };
  if (load.warmup > absl::ZeroDuration()) run(load.warmup, 0, nullptr);
  Result result;
  result.filter = filter;
  result.seconds = run(load.duration, load.count, &result.tally);
  return result;
}

// ---------------------------------------------------------------------------------------------
// The report

double Percentile(std::vector<int64_t>& v, double p) {  // Nearest rank; sorts v.
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t rank = static_cast<size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return static_cast<double>(v[std::clamp<size_t>(rank, 1, v.size()) - 1]) * 1e-6;  // ms
}

struct Summary {
  std::string filter;
  double seconds, calls, failed, calls_s, requests_s, frames_s, mb_out_s, mb_in_s;
  double p50, p95, p99, max, upload_p50, first_response_p50, download_p50;  // ms
  double upload_mb_s, download_mb_s;  // clip: one call's payload over its phase, median.
  std::map<std::string, int64_t> errors;
  std::map<std::string, std::string> first_message;
};

Summary Summarize(Result& r) {
  Tally& t = r.tally;
  const double s = r.seconds;
  Summary m{r.filter,
            s,
            static_cast<double>(t.calls),
            static_cast<double>(t.failed),
            t.calls / s,
            t.requests / s,
            t.frames / s,
            t.bytes_out / s / 1e6,
            t.bytes_in / s / 1e6,
            Percentile(t.latency_ns, 50),
            Percentile(t.latency_ns, 95),
            Percentile(t.latency_ns, 99),
            Percentile(t.latency_ns, 100),
            Percentile(t.upload_ns, 50),
            Percentile(t.first_response_ns, 50),
            Percentile(t.download_ns, 50),
            NAN,
            NAN,
            t.errors,
            t.first_message};
  if (t.calls > t.failed && !t.upload_ns.empty()) {
    const double bytes = static_cast<double>(t.bytes_out) / static_cast<double>(t.upload_ns.size());
    m.upload_mb_s = bytes / (m.upload_p50 * 1e3);  // bytes / ms / 1e3 = MB/s
    m.download_mb_s = bytes / (m.download_p50 * 1e3);
  }
  return m;
}

// The median, field by field, of several runs of one configuration (errors: summed).
Summary Median(const std::vector<Summary>& runs) {
  Summary m = runs[0];
  auto med = [&](double Summary::*f) {
    std::vector<double> v;
    for (const Summary& s : runs) v.push_back(s.*f);
    std::sort(v.begin(), v.end());
    m.*f = v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
  };
  for (auto f :
       {&Summary::seconds, &Summary::calls, &Summary::calls_s, &Summary::requests_s,
        &Summary::frames_s, &Summary::mb_out_s, &Summary::mb_in_s, &Summary::p50, &Summary::p95,
        &Summary::p99, &Summary::max, &Summary::upload_p50, &Summary::first_response_p50,
        &Summary::download_p50, &Summary::upload_mb_s, &Summary::download_mb_s}) {
    med(f);
  }
  m.failed = 0;
  m.errors.clear();
  for (const Summary& s : runs) {
    m.failed += s.failed;
    for (auto& [k, v] : s.errors) m.errors[k] += v;
    for (auto& [k, v] : s.first_message) m.first_message.emplace(k, v);
  }
  return m;
}

std::string Num(double v, int decimals) {  // JSON has no NaN.
  return std::isfinite(v) ? absl::StrFormat("%.*f", decimals, v) : "null";
}

std::string Json(const Summary& s) {
  std::string errors;
  for (auto& [k, v] : s.errors) {
    absl::StrAppend(&errors, errors.empty() ? "" : ",", "\"", k, "\":", v);
  }
  std::string messages;
  for (auto& [k, v] : s.first_message) {
    std::string escaped;
    for (char c : v) {
      if (c == '"' || c == '\\') escaped += '\\';
      if (static_cast<unsigned char>(c) >= 0x20) escaped += c;
    }
    absl::StrAppend(&messages, messages.empty() ? "" : ",", "\"", k, "\":\"", escaped, "\"");
  }
  return absl::StrCat(
      "{\"filter\":\"", s.filter, "\",\"seconds\":", Num(s.seconds, 3),
      ",\"calls\":", Num(s.calls, 0), ",\"failed\":", Num(s.failed, 0),
      ",\"calls_per_s\":", Num(s.calls_s, 3), ",\"requests_per_s\":", Num(s.requests_s, 1),
      ",\"frames_per_s\":", Num(s.frames_s, 1), ",\"mb_per_s_out\":", Num(s.mb_out_s, 2),
      ",\"mb_per_s_in\":", Num(s.mb_in_s, 2), ",\"latency_ms\":{\"p50\":", Num(s.p50, 4),
      ",\"p95\":", Num(s.p95, 4), ",\"p99\":", Num(s.p99, 4), ",\"max\":", Num(s.max, 4),
      "},\"upload_ms_p50\":", Num(s.upload_p50, 3),
      ",\"first_response_ms_p50\":", Num(s.first_response_p50, 3),
      ",\"download_ms_p50\":", Num(s.download_p50, 3),
      ",\"upload_phase_mb_per_s\":", Num(s.upload_mb_s, 1),
      ",\"download_phase_mb_per_s\":", Num(s.download_mb_s, 1), ",\"errors\":{", errors,
      "},\"error_messages\":{", messages, "}}");
}

std::string Text(const Summary& s, const std::string& label, bool clip) {
  std::string out = absl::StrFormat(
      "%-16s %7.2fs  %6.0f calls  %6.0f failed  %9.2f calls/s  %10.0f frames/s  "
      "%8.1f MB/s out  %8.1f MB/s in\n%16s latency ms: p50 %.3f  p95 %.3f  p99 %.3f  max %.3f",
      label, s.seconds, s.calls, s.failed, s.calls_s, s.frames_s, s.mb_out_s, s.mb_in_s, "", s.p50,
      s.p95, s.p99, s.max);
  if (clip) {
    absl::StrAppendFormat(&out,
                          "\n%16s phases ms p50: upload %.1f (%.0f MB/s), half-close to first "
                          "response %.1f, download %.1f (%.0f MB/s)",
                          "", s.upload_p50, s.upload_mb_s, s.first_response_p50, s.download_p50,
                          s.download_mb_s);
  } else {
    absl::StrAppendFormat(&out, "  (%.0f requests/s)", s.requests_s);
  }
  for (auto& [k, v] : s.errors) {
    absl::StrAppendFormat(&out, "\n%16s %s x %d: %s", "", k, v, s.first_message.at(k));
  }
  return out + "\n";
}

int Main() {
  Load load;
  load.rpc = absl::GetFlag(FLAGS_rpc);
  load.filter = absl::GetFlag(FLAGS_filter);
  load.mode = absl::GetFlag(FLAGS_mode);
  load.channels = absl::GetFlag(FLAGS_channels);
  load.frames = absl::GetFlag(FLAGS_frames);
  load.chunk_frames = absl::GetFlag(FLAGS_chunk_frames);
  load.frames_per_request = absl::GetFlag(FLAGS_frames_per_request);
  load.count = absl::GetFlag(FLAGS_count);
  load.concurrency = absl::GetFlag(FLAGS_concurrency);
  load.connections = absl::GetFlag(FLAGS_connections);
  load.window_requests = absl::GetFlag(FLAGS_window_requests);
  load.clip_read_concurrently = absl::GetFlag(FLAGS_clip_read_concurrently);
  load.rate = absl::GetFlag(FLAGS_rate);
  load.duration = absl::GetFlag(FLAGS_duration);
  load.warmup = absl::GetFlag(FLAGS_warmup);
  if (absl::GetFlag(FLAGS_quick)) {
    load.channels = std::min(load.channels, 8);
    load.frames = std::min<int64_t>(load.frames, 2000);
    load.chunk_frames = 500;
    load.concurrency = 2;
    load.duration = absl::Milliseconds(400);
    load.count = 0;
    load.warmup = absl::Milliseconds(50);
  }
  if (load.duration <= absl::ZeroDuration() && load.count <= 0) load.duration = absl::Seconds(10);
  const std::vector<std::string> filters = {"none", "moving_average", "bspline", "kalman"};
  std::string bad;
  if (load.rpc != "clip" && load.rpc != "stream") bad = "--rpc: expected clip or stream";
  const std::string wire_flag = absl::GetFlag(FLAGS_wire);
  if (wire_flag == "f64") {
    load.encoding = v1::SAMPLE_ENCODING_FLOAT64_LE;
  } else if (wire_flag == "f32") {
    load.encoding = v1::SAMPLE_ENCODING_FLOAT32_LE;
  } else if (wire_flag == "double") {
    load.encoding = v1::SAMPLE_ENCODING_REPEATED_DOUBLE;
  } else {
    bad = "--wire: expected f64, f32 or double";
  }
  if (load.chunk_frames == 0 && load.channels > 0) {  // About 1 MiB a request.
    load.chunk_frames = std::max<int64_t>(
        1, (int64_t{1} << 20) / (wire::ValueBytes(load.encoding) * load.channels));
  }
  if (std::find(filters.begin(), filters.end(), load.filter) == filters.end()) {
    bad = "--filter: expected none, moving_average, bspline or kalman";
  }
  if (load.rpc == "stream" && load.filter == "bspline") bad = "--filter=bspline: SmoothClip only";
  if (load.mode != "pingpong" && load.mode != "pipelined") bad = "--mode: pingpong or pipelined";
  if (load.channels < 1 || load.frames < 1 || load.chunk_frames < 1 ||
      load.frames_per_request < 1 || load.concurrency < 1 || load.connections < 1 ||
      load.window_requests < 1 || absl::GetFlag(FLAGS_repeat) < 1) {
    bad =
        "--channels, --frames, --chunk_frames, --frames_per_request, --concurrency, "
        "--connections, --window_requests and --repeat must be >= 1";
  }
  if (absl::GetFlag(FLAGS_server).empty() == absl::GetFlag(FLAGS_spawn).empty()) {
    bad = "give one of --server HOST:PORT and --spawn PATH_TO_SMOOTHD";
  }
  if (!bad.empty()) {
    std::fprintf(stderr, "smoothd_load: %s\n", bad.c_str());
    return 2;
  }

  std::unique_ptr<SpawnedServer> spawned;
  std::string target = absl::GetFlag(FLAGS_server);
  if (!absl::GetFlag(FLAGS_spawn).empty()) {
    spawned = SpawnedServer::Start(absl::GetFlag(FLAGS_spawn), absl::GetFlag(FLAGS_spawn_args));
    if (spawned == nullptr) return 1;
    target = absl::StrCat("127.0.0.1:", spawned->port());
  }
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (int i = 0; i < load.connections; ++i) {
    channels.push_back(NewChannel(target));
    if (!channels.back()->WaitForConnected(std::chrono::system_clock::now() +
                                           std::chrono::seconds(10))) {
      std::fprintf(stderr, "smoothd_load: could not connect to %s within 10 s\n", target.c_str());
      return 1;
    }
  }

  std::vector<std::string> order = {load.filter};
  if (absl::GetFlag(FLAGS_compare) && load.filter != "none") order = {"none", load.filter};
  std::map<std::string, std::vector<Summary>> runs;
  std::optional<std::string> died;
  for (int r = 0; r < absl::GetFlag(FLAGS_repeat) && !died; ++r) {
    for (const std::string& f : order) {
      Result result = RunOnce(load, f, channels);
      runs[f].push_back(Summarize(result));
      if (spawned != nullptr && (died = spawned->Died())) break;
    }
  }
  const bool clip = load.rpc == "clip";
  std::string header = absl::StrFormat(
      "%s %s: %d channels x %d frames%s, concurrency %d over %d connection(s), %s%s", target,
      clip ? "SmoothClip" : "StreamFilter", load.channels, load.frames,
      clip ? absl::StrFormat(" in chunks of %d, wire %s", load.chunk_frames,
                             absl::GetFlag(FLAGS_wire))
           : absl::StrFormat(" a stream, %d a request, %s%s", load.frames_per_request, load.mode,
                             load.rate > 0 ? absl::StrFormat(" at %g/s", load.rate) : ""),
      load.concurrency, load.connections,
      load.count > 0 ? absl::StrFormat("%d calls", load.count) : "",
      load.duration > absl::ZeroDuration()
          ? absl::StrCat(load.count > 0 ? " or " : "", absl::FormatDuration(load.duration))
          : "");
  std::map<std::string, Summary> medians;
  for (auto& [f, v] : runs) medians[f] = Median(v);
  int64_t failed = 0;
  for (auto& [f, m] : medians) failed += static_cast<int64_t>(m.failed);

  std::string ratio;
  if (order.size() == 2 && medians.size() == 2) {
    const Summary& a = medians.at("none");
    const Summary& b = medians.at(load.filter);
    ratio = absl::StrCat("\"time_per_call\":", Num(a.calls_s / b.calls_s, 3),
                         ",\"p50\":", Num(b.p50 / a.p50, 3), ",\"p99\":", Num(b.p99 / a.p99, 3),
                         ",\"frames_per_s\":", Num(b.frames_s / a.frames_s, 3));
  }
  std::string server_state = spawned == nullptr ? "" : died ? *died : "running";
  if (absl::GetFlag(FLAGS_json)) {
    std::string out = absl::StrFormat(
        "{\"target\":\"%s\",\"rpc\":\"%s\",\"channels\":%d,"
        "\"frames\":%d,\"concurrency\":%d,\"mode\":\"%s\",\"runs\":{",
        target, load.rpc, load.channels, load.frames, load.concurrency, clip ? "clip" : load.mode);
    bool first = true;
    for (auto& [f, v] : runs) {
      absl::StrAppend(&out, first ? "" : ",", "\"", f, "\":{\"median\":", Json(medians.at(f)),
                      ",\"each\":[");
      for (size_t i = 0; i < v.size(); ++i) absl::StrAppend(&out, i ? "," : "", Json(v[i]));
      absl::StrAppend(&out, "]}");
      first = false;
    }
    absl::StrAppend(&out, "}");
    if (!ratio.empty()) absl::StrAppend(&out, ",\"ratio_to_none\":{", ratio, "}");
    if (spawned != nullptr) absl::StrAppend(&out, ",\"server\":\"", server_state, "\"");
    std::printf("%s}\n", out.c_str());
  } else {
    std::printf("%s\n", header.c_str());
    for (const std::string& f : order) {
      if (!runs.count(f)) continue;
      const std::vector<Summary>& v = runs.at(f);
      for (size_t i = 0; v.size() > 1 && i < v.size(); ++i) {
        std::printf("%s", Text(v[i], absl::StrCat(f, " #", i + 1), clip).c_str());
      }
      std::printf("%s", Text(medians.at(f), v.size() > 1 ? f + " median" : f, clip).c_str());
    }
    if (!ratio.empty()) {
      const Summary& a = medians.at("none");
      const Summary& b = medians.at(load.filter);
      std::printf("%s / none: time a call x%.3f  p50 x%.3f  p99 x%.3f  frames/s x%.3f\n",
                  load.filter.c_str(), a.calls_s / b.calls_s, b.p50 / a.p50, b.p99 / a.p99,
                  b.frames_s / a.frames_s);
    }
  }
  if (spawned != nullptr) {
    if (died) {
      std::fprintf(stderr, "smoothd_load: the server %s during the run; it logged:\n%s",
                   died->c_str(), spawned->Tail().c_str());
      return 1;
    }
    const std::string how = spawned->Stop();
    if (how != "exited with code 0") {
      std::fprintf(stderr, "smoothd_load: the server %s on SIGTERM; it logged:\n%s", how.c_str(),
                   spawned->Tail().c_str());
      return 1;
    }
  }
  if (const double bound = absl::GetFlag(FLAGS_max_none_ratio); bound > 0 && !ratio.empty()) {
    const Summary& a = medians.at("none");
    const Summary& b = medians.at(load.filter);
    const double none_over_filter = b.calls_s / a.calls_s;  // Time a call: none / filter.
    if (!(none_over_filter <= bound)) {
      std::fprintf(stderr,
                   "smoothd_load: a call of filter none takes %.2fx a call of %s "
                   "(--max_none_ratio = %g): the transport floor has regressed\n",
                   none_over_filter, load.filter.c_str(), bound);
      return 1;
    }
    std::printf("check: none / %s time a call x%.3f <= %g\n", load.filter.c_str(), none_over_filter,
                bound);
  }
  if (failed > absl::GetFlag(FLAGS_max_errors)) {
    std::fprintf(stderr, "smoothd_load: %lld failed calls (--max_errors = %lld)\n",
                 static_cast<long long>(failed),
                 static_cast<long long>(absl::GetFlag(FLAGS_max_errors)));
    return 1;
  }
  return 0;
}

}  // namespace
}  // namespace smoothd::bench

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "load for smoothd: concurrent SmoothClip or StreamFilter calls, throughput, latency "
      "percentiles, errors.\nUsage: smoothd_load (--server=HOST:PORT | --spawn=PATH) [flags]");
  absl::ParseCommandLine(argc, argv);
  return smoothd::bench::Main();
}
