#pragma once

#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "obsfm/util/threading.h"

namespace obsfm {

// The resumable stages' work queue (extract: images, match: pairs). Workers
// take items in order and compute them in parallel; each result is
// committed (written to the workspace, counted, reported) under one lock
// as soon as it is ready, so an interrupted run keeps every committed item
// and a rerun only does the rest. The first exception stops handing out
// items; the items in flight finish and are committed (nothing computed is
// lost), then Run() rethrows it.
class WorkQueue {
 public:
  // num_threads: 0 = all cores; never more than the items.
  explicit WorkQueue(int num_threads) : num_threads_(num_threads) {}

  // The lock commits run under: work that reads what commits write (a
  // database) takes it too.
  std::mutex& commit_mutex() { return mutex_; }

  template <typename Result>
  void Run(size_t count, const std::function<Result(size_t)>& compute,
           const std::function<void(size_t, Result&)>& commit) {
    std::atomic<size_t> next{0};
    std::exception_ptr error;
    const int threads = std::min<int>(ResolveNumThreads(num_threads_),
                                      std::max<size_t>(1, count));
    std::vector<std::thread> workers;
    for (int t = 0; t < threads; ++t) {
      workers.emplace_back([&] {
        try {
          for (size_t k; (k = next.fetch_add(1)) < count;) {
            Result result = compute(k);
            std::lock_guard<std::mutex> lock(mutex_);
            commit(k, result);
          }
        } catch (...) {
          std::lock_guard<std::mutex> lock(mutex_);
          if (!error) error = std::current_exception();
          next = count;
        }
      });
    }
    for (auto& w : workers) w.join();
    if (error) std::rethrow_exception(error);
  }

 private:
  int num_threads_;
  std::mutex mutex_;
};

}  // namespace obsfm
