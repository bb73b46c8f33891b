#include "obsfm/util/string_util.h"

#include <gtest/gtest.h>

namespace obsfm {
namespace {

TEST(StringUtil, ConfinedNamesStayInTheFolder) {
  for (const char* ok : {"a.jpg", "sub/a.jpg", "..a.jpg", "a..jpg", "x/..y"}) {
    EXPECT_TRUE(IsConfinedName(ok)) << ok;
  }
  for (const char* bad : {"", "/etc/passwd", "../a.jpg", "../../etc/passwd",
                          "a/../../b", "a/..", "..", "a\nb", "a\x1b[31m"}) {
    EXPECT_FALSE(IsConfinedName(bad)) << bad;
  }
}

TEST(StringUtil, EchoTextEscapesAndCuts) {
  EXPECT_EQ(EchoText("a\nb\x1b[0m\tc"), "a\\nb\\x1b[0m\\tc");
  EXPECT_EQ(EchoText(std::string(100, 'x'), 5), "xxxxx... (100 characters)");
  EXPECT_EQ(ShortNumber(1e308), "1e+308");
  EXPECT_EQ(ShortNumber(100.8), "100.8");
}

TEST(StringUtil, ParseFiniteDoubleAcceptsNumbers) {
  EXPECT_DOUBLE_EQ(*ParseFiniteDouble("1.5"), 1.5);
  EXPECT_DOUBLE_EQ(*ParseFiniteDouble(" -2e3 "), -2000.0);
  EXPECT_DOUBLE_EQ(*ParseFiniteDouble("+46.84"), 46.84);
}

TEST(StringUtil, ParseFiniteDoubleRejectsGarbage) {
  EXPECT_FALSE(ParseFiniteDouble(""));
  EXPECT_FALSE(ParseFiniteDouble("abc"));
  EXPECT_FALSE(ParseFiniteDouble("1.5m"));
  EXPECT_FALSE(ParseFiniteDouble("nan"));
  EXPECT_FALSE(ParseFiniteDouble("NaN"));
  EXPECT_FALSE(ParseFiniteDouble("inf"));
  EXPECT_FALSE(ParseFiniteDouble("1e999"));
}

TEST(StringUtil, SplitCsvLineHandlesQuotes) {
  auto fields = SplitCsvLine(R"(a, "b,c" ,"d""e",,f )");
  ASSERT_TRUE(fields);
  ASSERT_EQ(fields->size(), 5u);
  EXPECT_EQ((*fields)[0], "a");
  EXPECT_EQ((*fields)[1], "b,c");
  EXPECT_EQ((*fields)[2], "d\"e");
  EXPECT_EQ((*fields)[3], "");
  EXPECT_EQ((*fields)[4], "f");
  EXPECT_FALSE(SplitCsvLine("\"open"));
}

TEST(StringUtil, GlobMatch) {
  EXPECT_TRUE(GlobMatch("*_N.jpg", "s01_e0001_N.jpg"));
  EXPECT_FALSE(GlobMatch("*_N.jpg", "s01_e0001_F.jpg"));
  EXPECT_TRUE(GlobMatch("DJI_00[12]?.JPG", "DJI_0018.JPG"));
}

TEST(StringUtil, TrimAndLower) {
  EXPECT_EQ(Trim("  x y \r"), "x y");
  EXPECT_EQ(ToLower("LaT"), "lat");
}

TEST(StringUtilTest, Fnv1aHasTheReferenceValues) {
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  // Chaining equals hashing the concatenation.
  EXPECT_EQ(Fnv1a64("bc", Fnv1a64("a")), Fnv1a64("abc"));
}

}  // namespace
}  // namespace obsfm

namespace obsfm {
namespace {

TEST(StringUtil, SplitLines) {
  EXPECT_EQ(SplitLines("a\r\nb\n\nc"),
            (std::vector<std::string>{"a", "b", "", "c"}));
  EXPECT_TRUE(SplitLines("").empty());
}

TEST(StringUtil, JoinFirstShortensLongLists) {
  EXPECT_EQ(JoinFirst({}, 2), "");
  EXPECT_EQ(JoinFirst({"a", "b"}, 2), "a, b");
  EXPECT_EQ(JoinFirst({"a", "b", "c"}, 2), "a, b, ...");
  EXPECT_EQ(JoinFirst({"a"}, 0), ", ...");
}

TEST(StringUtil, JoinPutsTheSeparatorBetweenParts) {
  EXPECT_EQ(Join({}, ", "), "");
  EXPECT_EQ(Join({"a"}, ", "), "a");
  EXPECT_EQ(Join({"a", "", "c"}, "/"), "a//c");
}

TEST(StringUtil, IsUtf8AcceptsWellFormedTextOnly) {
  EXPECT_TRUE(IsUtf8(""));
  EXPECT_TRUE(IsUtf8("DJI_0018.JPG"));
  EXPECT_TRUE(
      IsUtf8("Br\xC3\xBC"
             "cke_\xE6\x9D\xB1.jpg"));      // ü, 東
  EXPECT_TRUE(IsUtf8("\xF0\x9F\x93\xB7"));  // U+1F4F7
  EXPECT_FALSE(IsUtf8("bad\xFF.JPG"));      // never in UTF-8
  EXPECT_FALSE(
      IsUtf8("Br\xFC"
             "cke.jpg"));                    // Latin-1 ü
  EXPECT_FALSE(IsUtf8("\xC3"));              // cut short
  EXPECT_FALSE(IsUtf8("\xC0\xAF"));          // overlong '/'
  EXPECT_FALSE(IsUtf8("\xED\xA0\x80"));      // a surrogate
  EXPECT_FALSE(IsUtf8("\xF4\x90\x80\x80"));  // past U+10FFFF
  EXPECT_NE(PairListNameProblem("bad\xFF.JPG").find("not UTF-8"),
            std::string::npos);
  EXPECT_EQ(PairListNameProblem("Br\xC3\xBC"
                                "cke.jpg"),
            "");
}

}  // namespace
}  // namespace obsfm
