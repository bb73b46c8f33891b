#include "obsfm/util/json_lines.h"

#include <gtest/gtest.h>

namespace obsfm {
namespace {

TEST(JsonPointerLines, FindsValueLines) {
  const std::string text = R"({
  "cameras": [
    {
      "id": "nadir",
      "focal_px": 2742.0,
      "mount": {"pitch": 0, "roll": 0}
    },
    {"id": "a,b\"c", "width": 10}
  ],
  "ground_elevation": -3.5
})";
  const auto lines = JsonPointerLines(text);
  EXPECT_EQ(lines.at(""), 1);
  EXPECT_EQ(lines.at("/cameras"), 2);
  EXPECT_EQ(lines.at("/cameras/0"), 3);
  EXPECT_EQ(lines.at("/cameras/0/id"), 4);
  EXPECT_EQ(lines.at("/cameras/0/focal_px"), 5);
  EXPECT_EQ(lines.at("/cameras/0/mount/roll"), 6);
  EXPECT_EQ(lines.at("/cameras/1"), 8);
  EXPECT_EQ(lines.at("/cameras/1/width"), 8);
  EXPECT_EQ(lines.at("/ground_elevation"), 10);
  EXPECT_EQ(JsonLineOf(lines, "/cameras/1/height"), 8);
}

}  // namespace
}  // namespace obsfm
