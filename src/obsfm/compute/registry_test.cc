// The registry's rules for --backend and --device, on fake backends: which
// device each request gets, which errors say why, and auto's fallbacks.
#include "obsfm/compute/registry.h"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>

namespace obsfm {
namespace {

// A stand-in interface: says where it was made.
struct Probe {
  ComputeBackend backend = ComputeBackend::kCpu;
  int device = -1;
};
struct ProbeOptions {
  bool fail_on_gpu = false;  // the GPU factory throws (a driver failure)
};

ComputeDevice Device(ComputeBackend backend, int index, const std::string& name,
                     bool gpu, int rank) {
  ComputeDevice d;
  d.backend = backend;
  d.index = index;
  d.name = name;
  d.gpu = gpu;
  d.rank = rank;
  d.type = gpu ? "discrete GPU" : "CPU";
  return d;
}

void AddProbe(ComputeRegistry& registry, ComputeBackend backend) {
  registry.AddFactory<Probe, ProbeOptions>(
      backend, "probe", [](const ComputeDevice& d, const ProbeOptions& o) {
        if (o.fail_on_gpu) throw std::runtime_error("driver lost");
        return std::make_unique<Probe>(Probe{d.backend, d.index});
      });
}

std::unique_ptr<Probe> Make(const ComputeRegistry& registry,
                            ComputeBackend backend,
                            const std::string& device = "",
                            ProbeOptions options = {}) {
  return registry.Create<Probe, ProbeOptions>(
      {backend, device}, "probe", options,
      [](const ProbeOptions&) { return std::make_unique<Probe>(); });
}

// Vulkan: lavapipe (0) and a discrete GPU (1); OpenCL: PoCL (0), GPU (1).
void AddGpuMachine(ComputeRegistry& r) {
  r.AddBackend(ComputeBackend::kVulkan, [] {
    return std::vector<ComputeDevice>{
        Device(ComputeBackend::kVulkan, 0, "llvmpipe", false, 3),
        Device(ComputeBackend::kVulkan, 1, "NVIDIA H100", true, 0)};
  });
  r.AddBackend(ComputeBackend::kOpenCl, [] {
    return std::vector<ComputeDevice>{
        Device(ComputeBackend::kOpenCl, 0, "cpu-haswell (Portable)", false, 2),
        Device(ComputeBackend::kOpenCl, 1, "NVIDIA H100 (CUDA)", true, 0)};
  });
}

TEST(DeviceOfLocalRank, EachRankOfANodeTakesItsEntryOfTheList) {
  EXPECT_EQ(DeviceOfLocalRank("", 3), "");
  EXPECT_EQ(DeviceOfLocalRank("1", 3), "1");  // one device: every rank's
  EXPECT_EQ(DeviceOfLocalRank("0,1", 0), "0");
  EXPECT_EQ(DeviceOfLocalRank("0, 1", 1), "1");
  EXPECT_EQ(DeviceOfLocalRank("0,1", 2), "0");  // more ranks than GPUs
  EXPECT_EQ(DeviceOfLocalRank("A100,H100,", 2), "");
  // A list with an empty entry is refused at the flag, by its place.
  EXPECT_EQ(DeviceListProblem(""), "");
  EXPECT_EQ(DeviceListProblem("0, 1"), "");
  EXPECT_EQ(DeviceListProblem(",,,"),
            "entry 1 of ',,,' is empty: give a device (index or name) for "
            "each, e.g. 0,1");
  EXPECT_NE(DeviceListProblem("A100,H100,").find("entry 3 of"),
            std::string::npos);
}

TEST(ComputeRegistry, AutoTakesAVulkanGpuThenAnOpenClGpuThenTheCpu) {
  ComputeRegistry r;
  AddGpuMachine(r);
  // No implementation registered: the CPU.
  EXPECT_EQ(Make(r, ComputeBackend::kAuto)->backend, ComputeBackend::kCpu);
  AddProbe(r, ComputeBackend::kOpenCl);
  auto p = Make(r, ComputeBackend::kAuto);
  EXPECT_EQ(p->backend, ComputeBackend::kOpenCl);
  EXPECT_EQ(p->device, 1);  // the GPU, not PoCL
  AddProbe(r, ComputeBackend::kVulkan);
  p = Make(r, ComputeBackend::kAuto);
  EXPECT_EQ(p->backend, ComputeBackend::kVulkan);
  EXPECT_EQ(p->device, 1);  // the GPU, not lavapipe
  ASSERT_TRUE(r.AutoDeviceFor("probe").has_value());
  EXPECT_EQ(r.AutoDeviceFor("probe")->name, "NVIDIA H100");
  EXPECT_FALSE(r.AutoDeviceFor("SIFT").has_value());
  // Every GPU factory failing: warnings, then the CPU.
  EXPECT_EQ(Make(r, ComputeBackend::kAuto, "", {true})->backend,
            ComputeBackend::kCpu);
}

TEST(ComputeRegistry, AutoNeverTakesASoftwareDriverUnlessNamed) {
  ComputeRegistry r;
  r.AddBackend(ComputeBackend::kVulkan, [] {
    return std::vector<ComputeDevice>{
        Device(ComputeBackend::kVulkan, 0, "llvmpipe", false, 3)};
  });
  AddProbe(r, ComputeBackend::kVulkan);
  EXPECT_EQ(Make(r, ComputeBackend::kAuto)->backend, ComputeBackend::kCpu);
  EXPECT_EQ(r.Inventory().AutoDevice(), nullptr);
  EXPECT_EQ(Make(r, ComputeBackend::kAuto, "llvm")->backend,
            ComputeBackend::kVulkan);
  EXPECT_EQ(Make(r, ComputeBackend::kVulkan)->backend, ComputeBackend::kVulkan);
}

TEST(ComputeRegistry, DeviceByIndexOrNameSubstring) {
  ComputeRegistry r;
  AddGpuMachine(r);
  AddProbe(r, ComputeBackend::kVulkan);
  AddProbe(r, ComputeBackend::kOpenCl);
  EXPECT_EQ(Make(r, ComputeBackend::kVulkan, "0")->device, 0);
  EXPECT_EQ(Make(r, ComputeBackend::kVulkan, "H100")->device, 1);
  EXPECT_EQ(Make(r, ComputeBackend::kVulkan)->device, 1);  // best rank
  auto p = Make(r, ComputeBackend::kAuto, "Portable");
  EXPECT_EQ(p->backend, ComputeBackend::kOpenCl);
  EXPECT_EQ(p->device, 0);
}

TEST(ComputeRegistry, ExplicitRequestsThatCannotBeServedSayWhy) {
  ComputeRegistry r;
  AddGpuMachine(r);
  AddProbe(r, ComputeBackend::kVulkan);
  auto message = [&](ComputeBackend b, const std::string& device,
                     ProbeOptions o = {}) -> std::string {
    try {
      Make(r, b, device, o);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(message(ComputeBackend::kOpenCl, ""),
            "the opencl probe backend is not available in this build");
  EXPECT_EQ(message(ComputeBackend::kVulkan, "7"),
            "--device 7 matches no vulkan device (devices: vulkan 0: "
            "llvmpipe, CPU; vulkan 1: NVIDIA H100, discrete GPU)");
  EXPECT_NE(message(ComputeBackend::kAuto, "nope")
                .find("--device nope matches no device (devices: vulkan 0"),
            std::string::npos);
  EXPECT_NE(message(ComputeBackend::kCpu, "1").find("--device 1: the cpu"),
            std::string::npos);
  EXPECT_EQ(message(ComputeBackend::kVulkan, "", {true}),
            "backend vulkan: driver lost");
}

TEST(ComputeRegistry, BackendsWithoutDevicesAreListedWithTheReason) {
  ComputeRegistry r;
  r.AddBackend(ComputeBackend::kVulkan, []() -> std::vector<ComputeDevice> {
    throw std::runtime_error("cannot load the Vulkan loader libvulkan.so.1");
  });
  AddProbe(r, ComputeBackend::kVulkan);
  const ComputeInventory inv = r.Inventory();
  ASSERT_EQ(inv.unavailable.size(), 2u);
  EXPECT_EQ(inv.unavailable[0].first, ComputeBackend::kVulkan);
  EXPECT_EQ(inv.unavailable[1].second, "not registered in this program");
  ASSERT_EQ(inv.devices.size(), 1u);
  EXPECT_EQ(inv.devices[0].backend, ComputeBackend::kCpu);
  try {
    Make(r, ComputeBackend::kVulkan);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(
        e.what(),
        "backend vulkan: cannot load the Vulkan loader libvulkan.so.1");
  }
  EXPECT_EQ(Make(r, ComputeBackend::kAuto)->backend, ComputeBackend::kCpu);
  EXPECT_EQ(r.Implementations().at("probe").count(ComputeBackend::kVulkan), 1u);
}

}  // namespace
}  // namespace obsfm
