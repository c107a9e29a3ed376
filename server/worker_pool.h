// A few threads for the work a call's reactor must not do on gRPC's callback threads (decoding
// and validating a clip's chunks, fitting it, evaluating its responses): a task queue, first in
// first out. A call keeps at most one task queued or running, so its own work stays in order
// and needs no lock of its own.
#ifndef SMOOTHD_SERVER_WORKER_POOL_H_
#define SMOOTHD_SERVER_WORKER_POOL_H_

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace smoothd::server {

class WorkerPool {
 public:
  // `threads` <= 0: one a core.
  explicit WorkerPool(int threads);
  // Runs what is queued, then joins the threads.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  void Post(std::function<void()> task);
  int size() const { return static_cast<int>(threads_.size()); }

 private:
  void Run();

  std::mutex mu_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_WORKER_POOL_H_
