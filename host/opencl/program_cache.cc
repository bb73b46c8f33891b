#include "host/opencl/program_cache.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "obsfm/util/string_util.h"

namespace fs = std::filesystem;

namespace obsfm::opencl {
ProgramCache::ProgramCache(cl::Context context, cl::Device device)
    : context_(std::move(context)), device_(std::move(device)) {}

std::string ProgramCache::CacheFolder() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  const fs::path base = xdg && *xdg ? fs::path(xdg)
                        : home      ? fs::path(home) / ".cache"
                                    : fs::temp_directory_path();
  return (base / "obsfm" / "opencl").string();
}

std::string ProgramCache::Key(const std::string& source,
                              const std::string& options) const {
  const std::string device = device_.getInfo<CL_DEVICE_NAME>() + "|" +
                             device_.getInfo<CL_DRIVER_VERSION>();
  return fmt::format("{:016x}",
                     Fnv1a64(device, Fnv1a64(options, Fnv1a64(source))));
}

cl::Program ProgramCache::Get(const std::string& source,
                              const std::string& options) {
  const std::string key = Key(source, options);
  if (const auto it = programs_.find(key); it != programs_.end()) {
    return it->second;
  }
  const fs::path file = fs::path(CacheFolder()) / (key + ".bin");
  std::error_code ec;
  if (fs::exists(file, ec)) {
    try {
      std::ifstream in(file, std::ios::binary);
      std::ostringstream bytes;
      bytes << in.rdbuf();
      const std::string s = bytes.str();
      cl::Program::Binaries binaries = {
          std::vector<unsigned char>(s.begin(), s.end())};
      cl::Program program(context_, {device_}, binaries);
      program.build({device_}, options.c_str());
      programs_[key] = program;
      ++disk_hits_;
      return program;
    } catch (const cl::Error& e) {
      spdlog::info("opencl: cached program {} unusable ({}); rebuilding",
                   file.string(), e.err());
    }
  }
  cl::Program program(context_, source);
  try {
    program.build({device_}, options.c_str());
  } catch (const cl::Error&) {
    throw std::runtime_error(
        "OpenCL program build failed (" + options + "):\n" +
        program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_));
  }
  ++builds_;
  programs_[key] = program;
  // Best effort: a cache that cannot be written only costs a rebuild.
  try {
    const auto binaries = program.getInfo<CL_PROGRAM_BINARIES>();
    if (!binaries.empty() && !binaries[0].empty()) {
      fs::create_directories(file.parent_path(), ec);
      const fs::path tmp = file.string() + ".tmp";
      std::ofstream(tmp, std::ios::binary)
          .write(reinterpret_cast<const char*>(binaries[0].data()),
                 static_cast<std::streamsize>(binaries[0].size()));
      fs::rename(tmp, file, ec);
    }
  } catch (const cl::Error&) {
  }
  return program;
}

}  // namespace obsfm::opencl
