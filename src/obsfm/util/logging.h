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

// Whether WarnOnce has said `message` in this process: a command's closing
// list of warnings leaves those out.
bool WarnedOnce(const std::string& message);

// "PATH: WHY; skipped", the warning for an image left out, in one form for
// every stage that says it (so that WarnOnce knows it again).
std::string SkippedImageMessage(const std::string& path,
                                const std::string& why);

}  // namespace obsfm
