// obsfm devices
#include <fmt/format.h>
#include <spdlog/spdlog.h>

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
      for (const std::string what : {"image operations", "SIFT", "matching"}) {
        std::string backends;
        if (const auto it = implementations.find(what);
            it != implementations.end()) {
          for (const ComputeBackend b : it->second) {
            backends += BackendName(b) + ", ";
          }
        }
        const auto chosen = registry.AutoDeviceFor(what);
        fmt::print("{}: on {}cpu; auto: {}\n", what, backends,
                   chosen    ? DescribeDevice(*chosen)
                   : any_gpu ? std::string("cpu (no GPU backend has it yet)")
                             : std::string("cpu (no GPU)"));
      }
      return 0;
    };
  });
}

}  // namespace obsfm::cli
