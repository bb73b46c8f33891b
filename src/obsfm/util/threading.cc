#include "obsfm/util/threading.h"

#include <cblas.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace obsfm {

void UseOneBlasThreadPerCaller() {
  static std::once_flag once;
  std::call_once(once, [] { openblas_set_num_threads(1); });
}

int ResolveNumThreads(int requested) {
  if (requested > 0) return requested;
  return AllowedCores();
}

int AllowedCores() {
  // The cores this process may run on: taskset, a cgroup's cpuset, an MPI
  // launcher's binding or Slurm's allocation may give fewer than the node.
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0 && CPU_COUNT(&set) > 0) {
    return CPU_COUNT(&set);
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

size_t PhysicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<size_t>(pages) * page
                               : size_t{8} << 30;
}

void ParallelFor(size_t count, int num_threads,
                 const std::function<void(size_t, size_t)>& body) {
  const size_t threads = std::min<size_t>(std::max<size_t>(count, 1),
                                          ResolveNumThreads(num_threads));
  if (threads <= 1 || count < 2) {
    if (count > 0) body(0, count);
    return;
  }
  std::exception_ptr error;
  std::mutex error_mutex;
  std::vector<std::thread> workers;
  const size_t chunk = (count + threads - 1) / threads;
  for (size_t t = 0; t < threads; ++t) {
    const size_t begin = t * chunk, end = std::min(count, begin + chunk);
    if (begin >= end) break;
    workers.emplace_back([&, begin, end] {
      try {
        body(begin, end);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    });
  }
  for (auto& w : workers) w.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace obsfm
