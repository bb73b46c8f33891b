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
      const ComputeDevice* gpu = inv.AutoDevice();
      const auto implementations = registry.Implementations();
      for (const std::string what : {"image operations", "SIFT", "matching"}) {
        const auto it = implementations.find(what);
        std::string backends;
        const ComputeDevice* chosen = nullptr;
        if (it != implementations.end()) {
          for (const ComputeBackend b : it->second) {
            backends += BackendName(b) + ", ";
          }
          for (const ComputeBackend b :
               {ComputeBackend::kVulkan, ComputeBackend::kOpenCl}) {
            if (chosen || !it->second.count(b)) continue;
            for (const ComputeDevice& d : inv.devices) {
              if (d.backend == b && d.gpu &&
                  (!chosen || d.rank < chosen->rank)) {
                chosen = &d;
              }
            }
          }
        }
        fmt::print("{}: on {}cpu; auto: {}\n", what, backends,
                   chosen ? DescribeDevice(*chosen)
                          : std::string(gpu ? "cpu (no GPU backend has it yet)"
                                            : "cpu (no GPU: the native CPU "
                                              "code is faster than lavapipe "
                                              "and PoCL, tools/bench)"));
      }
      return 0;
    };
  });
}

}  // namespace obsfm::cli
