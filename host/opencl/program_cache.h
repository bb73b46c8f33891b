#pragma once

#include <map>
#include <string>

#include "host/opencl/opencl_config.h"

namespace obsfm::opencl {

// Built programs keyed by (source hash, -D options, device, driver
// version): in memory, and as binaries on disk under the user cache folder
// ($XDG_CACHE_HOME or ~/.cache)/obsfm/opencl, so a second run skips the
// compiler. A cache file that does not load is rebuilt from source.
class ProgramCache {
 public:
  explicit ProgramCache(cl::Context context, cl::Device device);

  // Throws std::runtime_error with the build log when the build fails.
  cl::Program Get(const std::string& source, const std::string& options);

  size_t builds() const { return builds_; }        // compiled from source
  size_t disk_hits() const { return disk_hits_; }  // loaded from disk

  static std::string CacheFolder();

 private:
  std::string Key(const std::string& source, const std::string& options) const;

  cl::Context context_;
  cl::Device device_;
  std::map<std::string, cl::Program> programs_;
  size_t builds_ = 0, disk_hits_ = 0;
};

}  // namespace obsfm::opencl
