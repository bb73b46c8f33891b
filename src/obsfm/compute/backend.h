#pragma once

#include <string>
#include <vector>

namespace obsfm {

// Where compute work runs. `kAuto` is a request only: a real GPU through
// Vulkan, else a GPU through OpenCL, else the native CPU code (a software
// driver such as lavapipe or PoCL only when asked for by name).
enum class ComputeBackend { kAuto, kVulkan, kOpenCl, kCpu };

// "auto", "vulkan", "opencl", "cpu"; std::invalid_argument otherwise.
ComputeBackend ParseBackend(const std::string& name);
std::string BackendName(ComputeBackend backend);
// "auto", "vulkan", "opencl", "cpu": what --backend takes.
std::vector<std::string> BackendNames();

// What a component asks for: a backend and, optionally, a device of it by
// index or a substring of its name (`--backend`, `--device`).
struct ComputeRequest {
  ComputeBackend backend = ComputeBackend::kAuto;
  std::string device;  // "": the best device of the backend
};

// The `--device` of one rank of an MPI run: a comma list gives the rank
// that is k-th on its node the k-th entry (modulo the list's length: one
// GPU per rank); a single device (or none) is every rank's.
std::string DeviceOfLocalRank(const std::string& devices, int local_rank);

// Why a `--device` comma list is no list of devices ("" when it is): an
// empty entry would give its rank the automatic choice.
std::string DeviceListProblem(const std::string& devices);

}  // namespace obsfm
