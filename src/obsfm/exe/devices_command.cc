// obsfm devices
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <string>

#include "obsfm/compute/registry.h"
#include "obsfm/exe/commands.h"

namespace obsfm::cli {

void AddDevicesCommand(CLI::App& app, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "devices",
      "lists compute backends and devices found (Vulkan, OpenCL, "
      "CPU)");
  cmd->callback([&run] {
    run = []() {
      const ComputeRegistry& registry = ComputeRegistry::Default();
      const ComputeInventory inv = registry.Inventory();
      fmt::print("{:<8} {:>3}  {:<16} {:>9}  {}\n", "backend", "#", "type",
                 "memory", "device / driver");
      for (const ComputeDevice& d : inv.devices) {
        fmt::print(
            "{:<8} {:>3}  {:<16} {:>9}  {}\n{:<40}{}\n", BackendName(d.backend),
            d.index, d.type,
            d.memory_bytes ? fmt::format("{} MB", d.memory_bytes >> 20) : "-",
            d.name, "", d.driver);
      }
      for (const auto& [backend, why] : inv.unavailable) {
        fmt::print("{}: unavailable: {}\n", BackendName(backend), why);
      }
      // What each interface runs on under --backend auto.
      const bool any_gpu = inv.AutoDevice() != nullptr;
      const auto implementations = registry.Implementations();
      // A backend built in but without a device here is said to be so, not
      // listed among those the work can run on.
      const auto has_device = [&](ComputeBackend b) {
        return std::any_of(
            inv.devices.begin(), inv.devices.end(),
            [b](const ComputeDevice& d) { return d.backend == b; });
      };
      for (const std::string what : {"image operations", "SIFT", "matching"}) {
        std::string usable, unusable;
        if (const auto it = implementations.find(what);
            it != implementations.end()) {
          for (const ComputeBackend b : it->second) {
            (has_device(b) ? usable : unusable) += BackendName(b) + ", ";
          }
        }
        if (!unusable.empty()) {
          unusable.resize(unusable.size() - 2);
          unusable = " (" + unusable + ": no device here)";
        }
        const auto chosen = registry.AutoDeviceFor(what);
        fmt::print("{}: on {}cpu{}; auto: {}\n", what, usable, unusable,
                   chosen    ? DescribeDevice(*chosen)
                   : any_gpu ? std::string("cpu (no GPU backend has it yet)")
                             : std::string("cpu (no GPU)"));
      }
      return 0;
    };
  });
}

}  // namespace obsfm::cli
