#include "host/vulkan/vulkan_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <string>

#include "host/vulkan/vulkan_error.h"

namespace obsfm::vulkan {
namespace {

struct Loaded {
  Functions functions;
  std::string error;  // empty when loaded
};

Loaded Load() {
  Loaded loaded;
  // OBSFM_VULKAN_LOADER names another loader library (tests, odd installs).
  const char* name = std::getenv("OBSFM_VULKAN_LOADER");
  if (!name || !*name) name = "libvulkan.so.1";
  void* library = dlopen(name, RTLD_NOW | RTLD_LOCAL);
  if (!library) {
    loaded.error = std::string("cannot load the Vulkan loader ") + name + " (" +
                   dlerror() + ")";
    return loaded;
  }
  // The loader exports every core function (trampolines dispatch on the
  // handle); the library stays loaded for the life of the process.
#define OBSFM_VK_LOAD(name)                                                    \
  loaded.functions.name = reinterpret_cast<PFN_##name>(dlsym(library, #name)); \
  if (!loaded.functions.name && loaded.error.empty()) {                        \
    loaded.error = "libvulkan.so.1 lacks " #name " (Vulkan 1.1 needed)";       \
  }
  OBSFM_VK_FUNCTIONS(OBSFM_VK_LOAD)
#undef OBSFM_VK_LOAD
  return loaded;
}

}  // namespace

const Functions& Vk() {
  static const Loaded loaded = Load();  // thread-safe initialisation
  if (!loaded.error.empty()) {
    throw VulkanError(loaded.error, VK_ERROR_INITIALIZATION_FAILED);
  }
  return loaded.functions;
}

}  // namespace obsfm::vulkan
