// ServerMetrics over prometheus-cpp: one registry holding the smoothd_* families, each created
// here once, and a collector of the process_* metrics that the Go and Python client libraries
// export by default and prometheus-cpp does not (their names and meanings are those libraries').
#include "server/metrics.h"

#include <dirent.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "CivetServer.h"  // CivetCallbacks, to hear why civetweb could not listen.
#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "absl/strings/strip.h"
#include "absl/time/time.h"
#include "prometheus/collectable.h"
#include "prometheus/counter.h"
#include "prometheus/exposer.h"
#include "prometheus/family.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/metric_family.h"
#include "prometheus/registry.h"
#include "prometheus/text_serializer.h"
#include "server/code_name.h"
#include "smoothd_version.h"

namespace smoothd::server {
namespace {

// From a GetCapabilities (about a millisecond) to a long clip or a stream held open for
// minutes; the upper buckets are coarse because there an alert asks "minutes or not".
const prometheus::Histogram::BucketBoundaries& CallDurationBuckets() {
  static const auto* buckets = new prometheus::Histogram::BucketBoundaries{
      0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120, 300};
  return *buckets;
}

// Pre-created at 0 so that rate() and absent-series alerts work before the first refusal.
constexpr const char* kRefusalReasons[] = {"memory", "concurrency", "draining", "unauthenticated"};

prometheus::MetricFamily OneValue(std::string name, std::string help, prometheus::MetricType type,
                                  double value) {
  prometheus::ClientMetric metric;
  if (type == prometheus::MetricType::Counter) {
    metric.counter.value = value;
  } else {
    metric.gauge.value = value;
  }
  return prometheus::MetricFamily{std::move(name), std::move(help), type, {std::move(metric)}};
}

// The fields of /proc/self/stat after "pid (comm)" (proc(5)): fields[0] is field 3, state.
// comm may hold spaces and parentheses, hence the last ')'.
std::optional<std::vector<std::string>> ProcSelfStatFields() {
  std::ifstream in("/proc/self/stat");
  std::string line;
  if (!std::getline(in, line)) return std::nullopt;
  const size_t comm_end = line.rfind(')');
  if (comm_end == std::string::npos) return std::nullopt;
  std::vector<std::string> fields =
      absl::StrSplit(absl::string_view(line).substr(comm_end + 1), ' ', absl::SkipEmpty());
  if (fields.size() < 22) return std::nullopt;  // Up to field 24, rss.
  return fields;
}
double StatField(const std::vector<std::string>& fields, int number) {
  double value = 0;
  return absl::SimpleAtod(fields[number - 3], &value) ? value : 0;
}

// Seconds since the epoch the process started: the boot time (/proc/stat "btime") plus the
// start's clock ticks after boot (field 22), as the Python client computes it.
std::optional<double> ProcessStartTimeSeconds() {
  const auto fields = ProcSelfStatFields();
  const long ticks = ::sysconf(_SC_CLK_TCK);
  if (!fields || ticks <= 0) return std::nullopt;
  std::ifstream in("/proc/stat");
  for (std::string line; std::getline(in, line);) {
    absl::string_view rest = line;
    double boot = 0;
    if (absl::ConsumePrefix(&rest, "btime ") && absl::SimpleAtod(rest, &boot)) {
      return boot + StatField(*fields, 22) / static_cast<double>(ticks);
    }
  }
  return std::nullopt;
}

// The descriptors open now, but not the one reading the directory.
std::optional<int> OpenFds() {
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return std::nullopt;
  const std::string own = std::to_string(::dirfd(dir));
  int count = 0;
  while (const dirent* entry = ::readdir(dir)) {
    const absl::string_view name = entry->d_name;
    if (name != "." && name != ".." && name != own) ++count;
  }
  ::closedir(dir);
  return count;
}

// A metric that cannot be read (no /proc) is left out rather than reported as 0.
class ProcessCollector : public prometheus::Collectable {
 public:
  ProcessCollector() : start_time_seconds_(ProcessStartTimeSeconds()) {}

  std::vector<prometheus::MetricFamily> Collect() const override {
    using prometheus::MetricType;
    std::vector<prometheus::MetricFamily> out;
    const long ticks = ::sysconf(_SC_CLK_TCK);
    const long page = ::sysconf(_SC_PAGESIZE);
    if (const auto fields = ProcSelfStatFields(); fields && ticks > 0 && page > 0) {
      out.push_back(
          OneValue("process_cpu_seconds_total", "Total user and system CPU time spent in seconds.",
                   MetricType::Counter, (StatField(*fields, 14) + StatField(*fields, 15)) / ticks));
      out.push_back(OneValue("process_virtual_memory_bytes", "Virtual memory size in bytes.",
                             MetricType::Gauge, StatField(*fields, 23)));
      out.push_back(OneValue("process_resident_memory_bytes", "Resident memory size in bytes.",
                             MetricType::Gauge, StatField(*fields, 24) * page));
    }
    if (start_time_seconds_) {
      out.push_back(OneValue("process_start_time_seconds",
                             "Start time of the process since unix epoch in seconds.",
                             MetricType::Gauge, *start_time_seconds_));
    }
    if (const auto fds = OpenFds()) {
      out.push_back(OneValue("process_open_fds", "Number of open file descriptors.",
                             MetricType::Gauge, *fds));
    }
    if (rlimit limit; ::getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
      out.push_back(OneValue("process_max_fds", "Maximum number of open file descriptors.",
                             MetricType::Gauge, static_cast<double>(limit.rlim_cur)));
    }
    return out;
  }

 private:
  const std::optional<double> start_time_seconds_;
};

// host:port: a host name or IPv4 address (or a bracketed IPv6 one), a colon, a port in
// [0, 65535]. Nothing else: civetweb would read a ',' as a second address and a trailing 's' or
// 'r' as TLS or a redirect.
bool IsHostPort(absl::string_view listen) {
  const size_t colon = listen.rfind(':');
  if (colon == absl::string_view::npos) return false;
  const absl::string_view host = listen.substr(0, colon);
  const absl::string_view port = listen.substr(colon + 1);
  int port_number = 0;
  if (port.empty() || port.size() > 5 || !std::ranges::all_of(port, absl::ascii_isdigit) ||
      !absl::SimpleAtoi(port, &port_number) || port_number > 65535) {
    return false;
  }
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    return std::ranges::all_of(host.substr(1, host.size() - 2), [](char c) {
      return absl::ascii_isxdigit(c) || c == ':' || c == '.';
    });
  }
  return !host.empty() && std::ranges::all_of(host, [](char c) {
    return absl::ascii_isalnum(c) || c == '.' || c == '-' || c == '_';
  });
}

// civetweb says why it could not listen only to its log callback, which carries no pointer of
// ours; it calls it on the thread that constructs the Exposer, so a thread_local collects what it
// says during one Serve(). Elsewhere (its worker threads, later) the callback declines, and
// civetweb, given no error_log_file, drops the message.
thread_local std::vector<std::string>* civetweb_log = nullptr;

int CollectCivetwebLog(const mg_connection* /*connection*/, const char* message) {
  if (civetweb_log == nullptr) return 0;
  civetweb_log->emplace_back(message);
  return 1;
}

}  // namespace

struct ServerMetrics::State {
  State()
      : registry(std::make_shared<prometheus::Registry>()),
        process(std::make_shared<ProcessCollector>()),
        calls(prometheus::BuildCounter()
                  .Name("smoothd_calls_total")
                  .Help("RPCs that ended, by method and by the gRPC status code they ended with "
                        "(OK, INVALID_ARGUMENT, RESOURCE_EXHAUSTED, ...).")
                  .Register(*registry)),
        call_duration(prometheus::BuildHistogram()
                          .Name("smoothd_call_duration_seconds")
                          .Help("Time from an RPC's start to its final status, in seconds, by "
                                "method (for StreamFilter, the stream's whole life).")
                          .Register(*registry)),
        in_flight(prometheus::BuildGauge()
                      .Name("smoothd_calls_in_flight")
                      .Help("RPCs started and not yet ended, by method.")
                      .Register(*registry)),
        frames(prometheus::BuildCounter()
                   .Name("smoothd_frames_total")
                   .Help("Frames (time steps) smoothed, by filter.")
                   .Register(*registry)),
        samples(prometheus::BuildCounter()
                    .Name("smoothd_samples_total")
                    .Help("Samples smoothed (frames x channels), by filter.")
                    .Register(*registry)),
        refusals(prometheus::BuildCounter()
                     .Name("smoothd_refusals_total")
                     .Help("RPCs refused before they ran, by reason: memory (the memory budget "
                           "could not hold the call), concurrency (max_concurrent_streams "
                           "reached), draining (the server is shutting down), unauthenticated "
                           "(no valid credentials).")
                     .Register(*registry)),
        memory_reserved(prometheus::BuildGauge()
                            .Name("smoothd_memory_reserved_bytes")
                            .Help("Memory the RPCs in flight have reserved from the memory "
                                  "budget, in bytes.")
                            .Register(*registry)
                            .Add({})),
        memory_budget(prometheus::BuildGauge()
                          .Name("smoothd_memory_budget_bytes")
                          .Help("The memory budget RPCs reserve from (--memory_budget), in bytes.")
                          .Register(*registry)
                          .Add({})) {
    prometheus::BuildGauge()
        .Name("smoothd_build_info")
        .Help("Always 1; the label says which smoothd version is running.")
        .Register(*registry)
        .Add({{"version", SMOOTHD_VERSION}})
        .Set(1);
    for (const char* reason : kRefusalReasons) refusals.Add({{"reason", reason}});
  }

  const std::shared_ptr<prometheus::Registry> registry;
  const std::shared_ptr<ProcessCollector> process;
  prometheus::Family<prometheus::Counter>& calls;
  prometheus::Family<prometheus::Histogram>& call_duration;
  prometheus::Family<prometheus::Gauge>& in_flight;
  prometheus::Family<prometheus::Counter>& frames;
  prometheus::Family<prometheus::Counter>& samples;
  prometheus::Family<prometheus::Counter>& refusals;
  prometheus::Gauge& memory_reserved;
  prometheus::Gauge& memory_budget;

  std::mutex serve_mutex;
  std::atomic<int> port{0};
  // Last, so that it stops serving (and joins civetweb's threads) before the rest goes.
  std::unique_ptr<prometheus::Exposer> exposer;
};

ServerMetrics::ServerMetrics() : state_(std::make_unique<State>()) {}
ServerMetrics::~ServerMetrics() = default;

absl::Status ServerMetrics::Serve(const std::string& listen) {
  const std::string flag = absl::StrCat("--metrics_listen = \"", listen, "\"");
  if (!IsHostPort(listen)) return absl::InvalidArgumentError(flag + ": expected host:port");
  std::lock_guard<std::mutex> lock(state_->serve_mutex);
  if (state_->exposer != nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat(flag, ": already serving metrics on port ", state_->port.load()));
  }
  static const CivetCallbacks* const callbacks = [] {
    auto* c = new CivetCallbacks;
    c->log_message = &CollectCivetwebLog;
    return c;
  }();
  std::vector<std::string> log;
  civetweb_log = &log;
  std::string reason;
  try {
    // Two threads serve scrapes (prometheus-cpp's default): one Prometheus, one person.
    state_->exposer = std::make_unique<prometheus::Exposer>(
        std::vector<std::string>{"listening_ports", listen, "num_threads", "2"}, callbacks);
    state_->exposer->RegisterCollectable(state_->registry);
    state_->exposer->RegisterCollectable(state_->process);
    const std::vector<int> ports = state_->exposer->GetListeningPorts();
    if (ports.empty()) {
      reason = "no listening port";
    } else {
      state_->port = ports.front();
    }
  } catch (const std::exception& e) {
    reason = log.empty() ? e.what() : absl::StrJoin(log, "; ");
  }
  civetweb_log = nullptr;
  if (!reason.empty()) {
    state_->exposer.reset();
    return absl::UnavailableError(absl::StrCat(flag, ": cannot listen there: ", reason));
  }
  return absl::OkStatus();
}

int ServerMetrics::port() const { return state_->port.load(); }

void ServerMetrics::CallStarted(absl::string_view method) {
  state_->in_flight.Add({{"method", std::string(method)}}).Increment();
}

void ServerMetrics::CallEnded(absl::string_view method, grpc::StatusCode code,
                              absl::Duration latency) {
  const std::string name(method);
  state_->in_flight.Add({{"method", name}}).Decrement();
  state_->calls.Add({{"method", name}, {"code", CodeName(code)}}).Increment();
  state_->call_duration.Add({{"method", name}}, CallDurationBuckets())
      .Observe(absl::ToDoubleSeconds(latency));
}

void ServerMetrics::Smoothed(absl::string_view filter, int64_t frames, int64_t samples) {
  const std::string name(filter);
  state_->frames.Add({{"filter", name}}).Increment(static_cast<double>(frames));
  state_->samples.Add({{"filter", name}}).Increment(static_cast<double>(samples));
}

void ServerMetrics::Refused(absl::string_view reason) {
  state_->refusals.Add({{"reason", std::string(reason)}}).Increment();
}

void ServerMetrics::SetMemory(int64_t reserved_bytes, int64_t budget_bytes) {
  state_->memory_reserved.Set(static_cast<double>(reserved_bytes));
  state_->memory_budget.Set(static_cast<double>(budget_bytes));
}

std::string ServerMetrics::Text() const {
  std::vector<prometheus::MetricFamily> families = state_->registry->Collect();
  for (prometheus::MetricFamily& family : state_->process->Collect()) {
    families.push_back(std::move(family));
  }
  return prometheus::TextSerializer().Serialize(families);
}

}  // namespace smoothd::server
