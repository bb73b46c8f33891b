#include "obsfm/compute/registry.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace obsfm {
namespace {

std::string ListDevices(const std::vector<ComputeDevice>& devices) {
  std::string out;
  for (const ComputeDevice& d : devices) {
    if (d.backend == ComputeBackend::kCpu) continue;
    out += (out.empty() ? "" : "; ") + DescribeDevice(d);
  }
  return out.empty() ? "none" : out;
}

std::string NotAvailable(ComputeBackend backend, const std::string& what) {
  return fmt::format("the {} {} backend is not available in this build",
                     BackendName(backend), what);
}

}  // namespace

ComputeRegistry& ComputeRegistry::Default() {
  static ComputeRegistry registry;
  return registry;
}

void ComputeRegistry::AddBackend(ComputeBackend backend,
                                 DeviceLister list_devices) {
  if (backend == ComputeBackend::kAuto || backend == ComputeBackend::kCpu) {
    throw std::invalid_argument("only GPU runtimes are registered");
  }
  std::lock_guard lock(mutex_);
  backends_[backend] = std::move(list_devices);
  inventory_.reset();
}

ComputeInventory ComputeRegistry::Inventory() const {
  std::lock_guard lock(mutex_);
  if (inventory_) return *inventory_;
  ComputeInventory inv;
  for (const ComputeBackend b :
       {ComputeBackend::kVulkan, ComputeBackend::kOpenCl}) {
    const auto it = backends_.find(b);
    if (it == backends_.end()) {
      inv.unavailable.push_back({b, "not registered in this program"});
      continue;
    }
    try {
      const std::vector<ComputeDevice> devices = it->second();
      if (devices.empty()) inv.unavailable.push_back({b, "no device"});
      inv.devices.insert(inv.devices.end(), devices.begin(), devices.end());
    } catch (const std::exception& e) {
      inv.unavailable.push_back({b, e.what()});
    }
  }
  ComputeDevice cpu;
  cpu.backend = ComputeBackend::kCpu;
  cpu.name = "native CPU code";
  cpu.type = "CPU";
  cpu.driver = "built in";
  inv.devices.push_back(cpu);
  inventory_ = inv;
  return inv;
}

std::map<std::string, std::set<ComputeBackend>>
ComputeRegistry::Implementations() const {
  std::lock_guard lock(mutex_);
  return implementations_;
}

std::vector<ComputeDevice> ComputeRegistry::AutoChoices(
    const std::function<bool(ComputeBackend)>& implemented) const {
  const ComputeInventory inv = Inventory();
  std::vector<ComputeDevice> out;
  for (const ComputeBackend b :
       {ComputeBackend::kVulkan, ComputeBackend::kOpenCl}) {
    const ComputeDevice* d = inv.BestGpu(b);
    if (d && implemented(b)) out.push_back(*d);
  }
  return out;
}

std::optional<ComputeDevice> ComputeRegistry::AutoDeviceFor(
    const std::string& what) const {
  const auto implementations = Implementations();
  const auto it = implementations.find(what);
  if (it == implementations.end()) return std::nullopt;
  const auto choices =
      AutoChoices([&](ComputeBackend b) { return it->second.count(b) > 0; });
  if (choices.empty()) return std::nullopt;
  return choices.front();
}

bool ComputeRegistry::HasFactory(std::type_index interface,
                                 ComputeBackend backend) const {
  std::lock_guard lock(mutex_);
  return factories_.count({interface, backend}) > 0;
}

std::any ComputeRegistry::FindFactory(std::type_index interface,
                                      ComputeBackend backend) const {
  std::lock_guard lock(mutex_);
  return factories_.at({interface, backend});
}

std::vector<ComputeDevice> ComputeRegistry::Candidates(
    const ComputeRequest& request, const std::string& what,
    std::type_index interface) const {
  const ComputeBackend backend = request.backend;
  if (backend == ComputeBackend::kCpu) {
    if (!request.device.empty()) {
      throw std::invalid_argument(
          "--device " + request.device +
          ": the cpu backend has no devices to choose (--device is for "
          "vulkan, opencl and auto)");
    }
    return {};
  }
  const ComputeInventory inv = Inventory();
  if (backend != ComputeBackend::kAuto) {
    if (!HasFactory(interface, backend)) {
      throw std::runtime_error(NotAvailable(backend, what));
    }
    for (const auto& [b, why] : inv.unavailable) {
      if (b == backend) {
        throw std::runtime_error("backend " + BackendName(b) + ": " + why);
      }
    }
    const std::vector<ComputeDevice> devices = inv.DevicesOf(backend);
    const ComputeDevice* d = FindDevice(devices, request.device);
    if (!d) {
      throw std::invalid_argument(fmt::format(
          "--device {} matches no {} device (devices: {})", request.device,
          BackendName(backend), ListDevices(devices)));
    }
    return {*d};
  }
  if (!request.device.empty()) {
    const ComputeDevice* d = FindDevice(inv.devices, request.device);
    if (!d || d->backend == ComputeBackend::kCpu) {
      throw std::invalid_argument(
          fmt::format("--device {} matches no device (devices: {})",
                      request.device, ListDevices(inv.devices)));
    }
    if (!HasFactory(interface, d->backend)) {
      spdlog::warn("{} on {}: {}; using the CPU", what, DescribeDevice(*d),
                   NotAvailable(d->backend, what));
      return {};
    }
    return {*d};
  }
  return AutoChoices(
      [&](ComputeBackend b) { return HasFactory(interface, b); });
}

void ComputeRegistry::WarnFallback(const std::optional<ComputeDevice>& device,
                                   const std::string& what,
                                   const std::string& why) {
  if (!device) {
    spdlog::warn("backend auto: {} failed ({}); the native CPU code", what,
                 why);
    return;
  }
  spdlog::warn("backend auto: {} on {} failed ({}); trying the next", what,
               DescribeDevice(*device), why);
}

}  // namespace obsfm
