#include "obsfm/util/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <mutex>
#include <set>

#include "obsfm/util/string_util.h"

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

namespace {

std::mutex warned_mutex;
std::set<std::string> warned;

}  // namespace

void WarnOnce(const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(warned_mutex);
    if (!warned.insert(message).second) return;
  }
  spdlog::warn("{}", message);
}

bool WarnedOnce(const std::string& message) {
  std::lock_guard<std::mutex> lock(warned_mutex);
  return warned.count(message) > 0;
}

std::string SkippedImageMessage(const std::string& path,
                                const std::string& why) {
  return EchoText(path, 300) + ": " + why + "; skipped";
}

}  // namespace obsfm
