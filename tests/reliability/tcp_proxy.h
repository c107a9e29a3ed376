// A TCP load balancer in the test process, as kube-proxy is in front of a Kubernetes Service:
// it balances connections, not calls. Each new connection is sent to one backend and stays
// there, bytes forwarded both ways (half-closes included) until either side closes it. A gRPC
// client on one long-lived channel therefore stays on the replica its connection reached,
// whatever replicas are added later, unless the server ends the connection (GOAWAY) and the
// client reconnects.
//
// Which backend a new connection goes to:
// - kRoundRobin, over the backends added so far: IPVS's default scheduler (iptables mode picks
//   at random with equal weights). Realistic, but whether a given reconnect lands on the new
//   replica depends on the turn, and gRPC 1.51 clients open a varying number of spare
//   connections at a GOAWAY (see scale_out_test.cc), which shifts the turn.
// - kNewest: the backend added last. The deterministic limit of the above: the first new
//   connection after a backend is added goes to it, so a test that waits for the new replica
//   depends on nothing but the client reconnecting.
//
// Header-only: the folder's CMakeLists.txt builds each *_test.cc with the harness library
// alone, and this file is not (yet) part of that library.
#ifndef SMOOTHD_TESTS_RELIABILITY_TCP_PROXY_H_
#define SMOOTHD_TESTS_RELIABILITY_TCP_PROXY_H_

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace smoothd::reliability {

class TcpProxy {
 public:
  enum class Policy { kRoundRobin, kNewest };

  // Listens on 127.0.0.1 at a free port. nullptr (and why, on stderr) if it cannot.
  static std::unique_ptr<TcpProxy> Start(Policy policy) {
    const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return Fail("socket");
    sockaddr_in address = Loopback(0);
    socklen_t length = sizeof(address);
    if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
        listen(fd, 64) != 0 ||
        getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
      close(fd);
      return Fail("bind/listen");
    }
    std::unique_ptr<TcpProxy> proxy(new TcpProxy(fd, ntohs(address.sin_port), policy));
    proxy->acceptor_ = std::thread([p = proxy.get()] { p->AcceptLoop(); });
    return proxy;
  }

  // Stops accepting, closes every connection, joins every thread.
  ~TcpProxy() {
    stop_.store(true);
    if (acceptor_.joinable()) acceptor_.join();
    std::vector<std::thread> pumps;
    {
      std::lock_guard<std::mutex> lock(mu_);
      pumps.swap(pumps_);
    }
    for (std::thread& pump : pumps) pump.join();
    close(listen_fd_);
  }

  TcpProxy(const TcpProxy&) = delete;
  TcpProxy& operator=(const TcpProxy&) = delete;

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

  // A backend on 127.0.0.1:`port`, a candidate from the next new connection on.
  void AddBackend(int port) {
    std::lock_guard<std::mutex> lock(mu_);
    backends_.push_back({port, 0});
  }

  // Every connection accepted, in order: when, and which backend (its index in the order
  // added) it was sent to.
  struct Connection {
    std::chrono::steady_clock::time_point accepted;
    size_t backend;
  };
  std::vector<Connection> Connections() const {
    std::lock_guard<std::mutex> lock(mu_);
    return connections_;
  }

  // Connections sent to each backend so far, in the order they were added.
  std::vector<int64_t> ConnectionsPerBackend() const {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<int64_t> out;
    for (const Backend& b : backends_) out.push_back(b.connections);
    return out;
  }

 private:
  struct Backend {
    int port;
    int64_t connections;
  };

  TcpProxy(int listen_fd, int port, Policy policy)
      : listen_fd_(listen_fd), port_(port), policy_(policy) {}

  static std::unique_ptr<TcpProxy> Fail(const char* what) {
    std::fprintf(stderr, "TcpProxy: %s: %s\n", what, std::strerror(errno));
    return nullptr;
  }

  static sockaddr_in Loopback(int port) {
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return address;
  }

  static void Prepare(int fd) {
    const int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
  }

  void AcceptLoop() {
    while (!stop_.load()) {
      pollfd listening{listen_fd_, POLLIN, 0};
      if (poll(&listening, 1, 50) <= 0) continue;  // 50 ms: how soon a stop is noticed.
      const int client = accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (client < 0) continue;
      int port = 0;
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (!backends_.empty()) {
          const size_t index =
              policy_ == Policy::kNewest ? backends_.size() - 1 : next_++ % backends_.size();
          Backend& chosen = backends_[index];
          ++chosen.connections;
          connections_.push_back({std::chrono::steady_clock::now(), index});
          port = chosen.port;
        }
      }
      const int backend = port == 0 ? -1 : socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
      const sockaddr_in address = Loopback(port);
      if (backend < 0 ||
          connect(backend, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
        // As a balancer with a dead endpoint: the client sees its connection closed.
        if (backend >= 0) close(backend);
        close(client);
        continue;
      }
      Prepare(client);
      Prepare(backend);
      std::lock_guard<std::mutex> lock(mu_);
      pumps_.emplace_back([this, client, backend] { Pump(client, backend); });
    }
  }

  // One direction of a connection: bytes read from `from` and not yet written to `to`.
  struct Direction {
    int from;
    int to;
    std::array<char, 64 * 1024> buffer{};
    size_t begin = 0;
    size_t end = 0;
    bool eof = false;  // `from` half-closed; passed on to `to` once the buffer is empty.
    bool done = false;
  };

  // Forwards both ways until both sides have closed (or either fails, or the proxy stops).
  void Pump(int client, int backend) {
    auto up = std::make_unique<Direction>();
    auto down = std::make_unique<Direction>();
    up->from = down->to = client;
    up->to = down->from = backend;
    bool failed = false;
    while (!stop_.load() && !failed && !(up->done && down->done)) {
      std::array<pollfd, 2> fds{pollfd{client, 0, 0}, pollfd{backend, 0, 0}};
      for (Direction* d : {up.get(), down.get()}) {
        pollfd& from = fds[d->from == client ? 0 : 1];
        pollfd& to = fds[d->to == client ? 0 : 1];
        if (d->begin < d->end) {
          to.events |= POLLOUT;
        } else if (!d->eof) {
          from.events |= POLLIN;
        }
      }
      // A side nothing is awaited from is left out: its hang-up would otherwise wake the poll
      // at once, again and again.
      for (pollfd& fd : fds) {
        if (fd.events == 0) fd.fd = -1;
      }
      if (poll(fds.data(), fds.size(), 50) < 0 && errno != EINTR) break;
      for (Direction* d : {up.get(), down.get()}) {
        if (d->done) continue;
        if (d->begin == d->end && !d->eof) {
          const ssize_t n = recv(d->from, d->buffer.data(), d->buffer.size(), 0);
          if (n > 0) {
            d->begin = 0;
            d->end = static_cast<size_t>(n);
          } else if (n == 0) {
            d->eof = true;
          } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
            failed = true;  // A reset: reset the other side too (both closed below).
          }
        }
        if (d->begin < d->end) {
          const ssize_t n =
              send(d->to, d->buffer.data() + d->begin, d->end - d->begin, MSG_NOSIGNAL);
          if (n > 0) {
            d->begin += static_cast<size_t>(n);
          } else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
            failed = true;
          }
        }
        if (d->eof && d->begin == d->end) {
          shutdown(d->to, SHUT_WR);
          d->done = true;
        }
      }
    }
    if (failed || stop_.load()) {
      // SO_LINGER 0: close with a reset, as a connection cut in the middle looks.
      const linger reset{1, 0};
      setsockopt(client, SOL_SOCKET, SO_LINGER, &reset, sizeof(reset));
      setsockopt(backend, SOL_SOCKET, SO_LINGER, &reset, sizeof(reset));
    }
    close(client);
    close(backend);
  }

  const int listen_fd_;
  const int port_;
  const Policy policy_;
  std::atomic<bool> stop_{false};
  std::thread acceptor_;
  mutable std::mutex mu_;
  std::vector<Backend> backends_;        // Guarded by mu_.
  size_t next_ = 0;                      // Guarded by mu_: the next turn (kRoundRobin).
  std::vector<Connection> connections_;  // Guarded by mu_.
  std::vector<std::thread> pumps_;       // Guarded by mu_.
};

}  // namespace smoothd::reliability

#endif  // SMOOTHD_TESTS_RELIABILITY_TCP_PROXY_H_
