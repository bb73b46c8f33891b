#include "obsfm/util/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <mutex>
#include <set>

namespace obsfm {

void InitLogging(int verbosity) {
  auto logger = spdlog::get("obsfm");
  if (!logger) logger = spdlog::stderr_color_mt("obsfm");
  logger->set_pattern("%^%l%$: %v");
  spdlog::set_default_logger(logger);
  spdlog::set_level(verbosity <= 0   ? spdlog::level::warn
                    : verbosity == 1 ? spdlog::level::info
                                     : spdlog::level::debug);
}

void WarnOnce(const std::string& message) {
  static std::mutex mutex;
  static std::set<std::string> said;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!said.insert(message).second) return;
  }
  spdlog::warn("{}", message);
}

}  // namespace obsfm
