#pragma once

#include <cstddef>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>

#include "obsfm/util/timer.h"

namespace obsfm {

// Called by long stages as work completes: (done, total). May be called from
// worker threads (callers serialise the calls).
using ProgressCallback = std::function<void(size_t done, size_t total)>;

// A progress display for one stage. On a terminal: one bar redrawn in place
// with counts, elapsed time and ETA; otherwise plain lines at every tenth of
// the work (logs stay readable). Thread safe.
class ProgressBar {
 public:
  // `stream` null: stderr. `interactive` unset: whether stream is a terminal.
  ProgressBar(std::string label, std::string unit, FILE* stream = nullptr,
              int interactive = -1);
  ~ProgressBar();  // finishes the line
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void Update(size_t done, size_t total);
  // Ends the display with a closing note ("90 images, 46.3 s").
  void Finish(const std::string& note = "");
  ProgressCallback Callback();

  // The line drawn on a terminal, without the carriage return (tests).
  static std::string BarLine(const std::string& label, const std::string& unit,
                             size_t done, size_t total, double elapsed_s,
                             int width = 28);

 private:
  std::string label_, unit_;
  FILE* stream_;
  bool interactive_;
  Timer timer_;
  std::mutex mutex_;
  int last_tenth_ = -1;
  double last_draw_s_ = -1;
  size_t done_ = 0, total_ = 0;
  bool finished_ = false;
};

// Formats seconds as "12.3 s", "4 min 05 s" or "1 h 02 min".
std::string FormatDuration(double seconds);

}  // namespace obsfm
