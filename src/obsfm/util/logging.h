#pragma once

#include <spdlog/spdlog.h>

#include <string>

namespace obsfm {

// Sends all log output to stderr (stdout is kept for results) with a short
// pattern. verbosity: 0 = warnings, 1 = info (default), 2 = debug.
void InitLogging(int verbosity = 1);

// A warning said once a process: the stages of one run read the same
// images' metadata again, and each reading would repeat it.
void WarnOnce(const std::string& message);

}  // namespace obsfm
