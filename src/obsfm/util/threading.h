#pragma once

#include <cstddef>
#include <functional>

namespace obsfm {

// Number of worker threads to use for a requested count (0 = all cores
// this process may run on).
int ResolveNumThreads(int requested);

// The cores this process may run on (its CPU affinity).
int AllowedCores();

// This machine's physical memory (8 GiB when the system does not say).
size_t PhysicalMemoryBytes();

// One BLAS thread for every thread that calls the BLAS (OpenBLAS, which also
// serves SuiteSparse in Ceres through libblas): its callers already spread
// the work over the cores, so that --threads stays the program's. Once for
// the process; later calls do nothing.
void UseOneBlasThreadPerCaller();

// Calls body(begin, end) on contiguous chunks of [0, count) from num_threads
// threads and waits for all. The first exception thrown is rethrown.
void ParallelFor(size_t count, int num_threads,
                 const std::function<void(size_t begin, size_t end)>& body);

}  // namespace obsfm
