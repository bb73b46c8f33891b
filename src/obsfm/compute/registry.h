#pragma once

#include <any>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <typeindex>
#include <utility>
#include <vector>

#include "obsfm/compute/backend.h"
#include "obsfm/compute/device.h"

namespace obsfm {

// The GPU runtimes a program has and the implementations of library
// interfaces (ImageOps, FeatureExtractor, FeatureMatcher) each offers. The
// library never includes host/: the program's entry point registers what
// host/ built (host/register_backends.h), and each interface's Create()
// asks the registry, so `--backend` and `--device` mean the same thing
// everywhere:
// - `cpu`: the native CPU code;
// - `vulkan` or `opencl`: that backend's device (the named one, else the
//   best); anything in the way (not built, no driver, no such device, no
//   implementation of the interface yet) is an error saying so;
// - `auto`: a real GPU through Vulkan, else through OpenCL, else the CPU; a
//   GPU backend that fails to start is one warning and the next choice. A
//   `--device` under auto must name a device of some backend; software
//   drivers (lavapipe, PoCL) are used only when named so, or where an
//   interface's auto fallback (AddAutoFallback) takes one because it is
//   faster there (SIFT on large images on PoCL).
class ComputeRegistry {
 public:
  // A backend's devices; throws std::runtime_error saying why it has none
  // (no loader, no ICD, not built).
  using DeviceLister = std::function<std::vector<ComputeDevice>()>;
  template <typename Interface, typename Options>
  using Factory = std::function<std::unique_ptr<Interface>(const ComputeDevice&,
                                                           const Options&)>;

  // The program's registry: only the CPU until the entry point registers
  // the GPU backends.
  static ComputeRegistry& Default();

  void AddBackend(ComputeBackend backend, DeviceLister list_devices);

  // An implementation of Interface (named `what` in messages, "SIFT") on
  // the devices of `backend`.
  template <typename Interface, typename Options>
  void AddFactory(ComputeBackend backend, const std::string& what,
                  Factory<Interface, Options> factory) {
    std::lock_guard lock(mutex_);
    factories_[{std::type_index(typeid(Interface)), backend}] =
        std::move(factory);
    implementations_[what].insert(backend);
  }

  // What `auto` makes of Interface on a machine where no GPU serves it,
  // before the native CPU code: a factory that may decline (nullptr), for
  // an interface whose software-driver kernels beat the native code. Not
  // used when --device is given.
  template <typename Interface, typename Options>
  void AddAutoFallback(
      const std::function<std::unique_ptr<Interface>(const Options&)>&
          factory) {
    std::lock_guard lock(mutex_);
    auto_fallbacks_[std::type_index(typeid(Interface))] = factory;
  }

  // Devices of every registered backend (listed once, then cached) and the
  // native CPU; a backend never registered is "unavailable".
  ComputeInventory Inventory() const;
  // Per interface name, the GPU backends that implement it.
  std::map<std::string, std::set<ComputeBackend>> Implementations() const;
  // What `--backend auto` runs the interface named `what` on: the best real
  // GPU of the first backend (Vulkan, OpenCL) that implements it; nothing
  // for the native CPU code.
  std::optional<ComputeDevice> AutoDeviceFor(const std::string& what) const;

  // Interface on the backend and device of `request` (see the class
  // comment); `create_cpu` makes the native CPU one.
  template <typename Interface, typename Options>
  std::unique_ptr<Interface> Create(
      const ComputeRequest& request, const std::string& what,
      const Options& options,
      const std::function<std::unique_ptr<Interface>(const Options&)>&
          create_cpu) const;

 private:
  using Key = std::pair<std::type_index, ComputeBackend>;
  // The devices to try in order (none: the CPU); throws
  // std::runtime_error for a request that cannot be served.
  std::vector<ComputeDevice> Candidates(const ComputeRequest& request,
                                        const std::string& what,
                                        std::type_index interface) const;
  // Auto's choices without --device: the best real GPU of each backend
  // (Vulkan, then OpenCL) that `implemented` accepts.
  std::vector<ComputeDevice> AutoChoices(
      const std::function<bool(ComputeBackend)>& implemented) const;
  bool HasFactory(std::type_index interface, ComputeBackend backend) const;
  std::any FindFactory(std::type_index interface, ComputeBackend b) const;
  // A device of auto's that failed (none: the auto fallback).
  static void WarnFallback(const std::optional<ComputeDevice>& device,
                           const std::string& what, const std::string& why);

  mutable std::mutex mutex_;
  std::map<ComputeBackend, DeviceLister> backends_;
  std::map<Key, std::any> factories_;
  std::map<std::string, std::set<ComputeBackend>> implementations_;
  std::map<std::type_index, std::any> auto_fallbacks_;
  mutable std::optional<ComputeInventory> inventory_;
};

template <typename Interface, typename Options>
std::unique_ptr<Interface> ComputeRegistry::Create(
    const ComputeRequest& request, const std::string& what,
    const Options& options,
    const std::function<std::unique_ptr<Interface>(const Options&)>& create_cpu)
    const {
  const std::type_index interface(typeid(Interface));
  for (const ComputeDevice& device : Candidates(request, what, interface)) {
    const auto factory = std::any_cast<Factory<Interface, Options>>(
        FindFactory(interface, device.backend));
    try {
      return factory(device, options);
    } catch (const std::exception& e) {
      if (request.backend != ComputeBackend::kAuto) {
        throw std::runtime_error("backend " + BackendName(device.backend) +
                                 ": " + e.what());
      }
      WarnFallback(device, what, e.what());
    }
  }
  if (request.backend == ComputeBackend::kAuto && request.device.empty()) {
    std::any fallback;
    {
      std::lock_guard lock(mutex_);
      const auto it = auto_fallbacks_.find(interface);
      if (it != auto_fallbacks_.end()) fallback = it->second;
    }
    if (fallback.has_value()) {
      using Fallback =
          std::function<std::unique_ptr<Interface>(const Options&)>;
      try {
        if (auto made = std::any_cast<Fallback>(fallback)(options)) {
          return made;
        }
      } catch (const std::exception& e) {
        WarnFallback(std::nullopt, what, e.what());
      }
    }
  }
  return create_cpu(options);
}

}  // namespace obsfm
