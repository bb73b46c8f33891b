#include "obsfm/util/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace obsfm {
namespace {

std::string ReadAll(FILE* f) {
  std::rewind(f);
  std::string s;
  char buffer[512];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) s.append(buffer, n);
  return s;
}

TEST(ProgressTest, BarLineShowsCountsAndEta) {
  const std::string line =
      ProgressBar::BarLine("extract", "images", 25, 100, 10.0, 20);
  EXPECT_EQ(line,
            "extract  [#####...............] 25/100 images  25%  10.0 s  "
            "ETA 30.0 s");
  EXPECT_NE(ProgressBar::BarLine("m", "pairs", 5, 5, 2.0).find("done"),
            std::string::npos);
  EXPECT_NE(ProgressBar::BarLine("m", "pairs", 0, 5, 2.0).find("ETA ?"),
            std::string::npos);
}

TEST(ProgressTest, PlainLinesAtEveryTenth) {
  FILE* f = std::tmpfile();
  {
    ProgressBar bar("match", "pairs", f, /*interactive=*/0);
    for (size_t i = 1; i <= 200; ++i) bar.Update(i, 200);
    bar.Finish("200 verified");
  }
  const std::string out = ReadAll(f);
  std::fclose(f);
  size_t lines = 0;
  for (char c : out) lines += c == '\n';
  // The first item (0 %), 10 %, 20 %, ..., 100 %, and the closing note.
  EXPECT_EQ(lines, 12u) << out;
  EXPECT_NE(out.find("match: 200/200 pairs (100%)"), std::string::npos);
  EXPECT_NE(out.find("match: 200 verified"), std::string::npos);
  EXPECT_EQ(out.find('\r'), std::string::npos);
}

TEST(ProgressTest, FormatsDurations) {
  EXPECT_EQ(FormatDuration(12.34), "12.3 s");
  EXPECT_EQ(FormatDuration(245), "4 min 05 s");
  EXPECT_EQ(FormatDuration(3720), "1 h 02 min");
}

}  // namespace
}  // namespace obsfm
