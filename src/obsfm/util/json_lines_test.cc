#include "obsfm/util/json_lines.h"

#include <gtest/gtest.h>

#include "obsfm/util/error.h"

namespace obsfm {
namespace {

TEST(CheckJsonLimits, RefusesDeepNestingAtItsLineAndHugeTexts) {
  // 100 000 levels in 200 KB: refused before any parser sees it.
  const std::string deep = "{\"a\":\n" + std::string(100000, '[');
  try {
    CheckJsonLimits(deep, "rig.json");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "rig.json");
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.message(), "JSON nested deeper than 64 levels");
  }
  // Brackets inside strings, escaped quotes included, do not count.
  const std::string quoted =
      "{\"s\": \"" + std::string(200, '[') + "\\\"" + "\", \"t\": [[1]]}";
  EXPECT_NO_THROW(CheckJsonLimits(quoted, "x.json"));
  EXPECT_NO_THROW(
      CheckJsonLimits(std::string(64, '[') + std::string(64, ']'), "x.json"));
  EXPECT_THROW(CheckJsonLimits(std::string(65, '['), "x.json"), InputError);
  EXPECT_THROW(CheckJsonLimits(std::string(100, ' '), "x.json", 64, 99),
               InputError);
}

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
