#include "obsfm/util/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>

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

}  // namespace obsfm
