#pragma once

#include <spdlog/spdlog.h>

namespace obsfm {

// Sends all log output to stderr (stdout is kept for results) with a short
// pattern. verbosity: 0 = warnings, 1 = info (default), 2 = debug.
void InitLogging(int verbosity = 1);

}  // namespace obsfm
