#pragma once
/// @file thread_pool.h
/// @brief A fixed set of worker threads for data-parallel loops (the particle filter's per-particle
/// work). parallelFor(n, fn) calls fn(i) exactly once for every i in [0, n), spread over the
/// workers and the calling thread, and returns when every call is done. Which thread runs which i
/// is not fixed, so fn(i) must only write state owned by i; then results never depend on the
/// thread count. fn must not throw.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rolab {

class ThreadPool {
 public:
  /// `threads` counts the calling thread: 1 runs everything inline, 0 uses one per core.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  void parallelFor(std::size_t n, const std::function<void(std::size_t)>& fn);

 private:
  void workerLoop();
  void runChunks();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable work_ready_, work_done_;
  std::uint64_t generation_ = 0;  // one per parallelFor; guarded by mutex_
  int busy_ = 0;                  // workers still inside the current job; guarded by mutex_
  bool stop_ = false;
  // The current job; written under mutex_ before generation_ moves, read by workers after.
  const std::function<void(std::size_t)>* fn_ = nullptr;
  std::size_t n_ = 0, chunk_ = 1;
  std::atomic<std::size_t> next_{0};
};

}  // namespace rolab
