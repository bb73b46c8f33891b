#include "obsfm/util/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace obsfm {

std::string FormatDuration(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return "?";
  if (seconds < 60) return fmt::format("{:.1f} s", seconds);
  const long s = std::lround(seconds);
  if (s < 3600) return fmt::format("{} min {:02d} s", s / 60, s % 60);
  return fmt::format("{} h {:02d} min", s / 3600, (s % 3600) / 60);
}

ProgressBar::ProgressBar(std::string label, std::string unit, FILE* stream,
                         int interactive)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      stream_(stream ? stream : stderr) {
  interactive_ =
      interactive >= 0 ? interactive != 0 : isatty(fileno(stream_)) != 0;
}

ProgressBar::~ProgressBar() { Finish(); }

std::string ProgressBar::BarLine(const std::string& label,
                                 const std::string& unit, size_t done,
                                 size_t total, double elapsed_s, int width) {
  const double fraction =
      total ? std::min(1.0, static_cast<double>(done) / total) : 1.0;
  const int filled = static_cast<int>(std::floor(fraction * width));
  std::string bar(filled, '#');
  bar.resize(width, '.');
  std::string eta = "ETA ?";
  if (done > 0 && done < total) {
    eta = "ETA " + FormatDuration(elapsed_s / done * (total - done));
  } else if (done >= total) {
    eta = "done";
  }
  return fmt::format("{:<8} [{}] {}/{} {} {:>3.0f}%  {}  {}", label, bar, done,
                     total, unit, 100 * fraction, FormatDuration(elapsed_s),
                     eta);
}

void ProgressBar::Update(size_t done, size_t total) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  done_ = done;
  total_ = total;
  const double now = timer_.ElapsedSeconds();
  if (interactive_) {
    // Redraw at most 10 times a second.
    if (done < total && now - last_draw_s_ < 0.1) return;
    last_draw_s_ = now;
    fmt::print(stream_, "\r{}\x1b[K", BarLine(label_, unit_, done, total, now));
    std::fflush(stream_);
    return;
  }
  const int tenth =
      total ? static_cast<int>(10 * std::min(done, total) / total) : 10;
  if (tenth == last_tenth_) return;
  last_tenth_ = tenth;
  fmt::print(stream_, "{}: {}/{} {} ({}%), {}\n", label_, done, total, unit_,
             tenth * 10, FormatDuration(now));
  std::fflush(stream_);
}

void ProgressBar::Finish(const std::string& note) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  const double now = timer_.ElapsedSeconds();
  if (interactive_) {
    fmt::print(stream_, "\r{}\x1b[K{}\n",
               BarLine(label_, unit_, done_, total_, now),
               note.empty() ? "" : "  " + note);
  } else if (!note.empty()) {
    fmt::print(stream_, "{}: {}\n", label_, note);
  }
  std::fflush(stream_);
}

ProgressCallback ProgressBar::Callback() {
  return [this](size_t done, size_t total) { Update(done, total); };
}

}  // namespace obsfm
