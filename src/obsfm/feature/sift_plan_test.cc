// The feature budget's arithmetic, which every backend shares, on counts
// small enough to follow by hand.
#include "obsfm/feature/sift_plan.h"

#include <gtest/gtest.h>

#include <utility>
#include <vector>

namespace obsfm {
namespace {

TEST(SiftPlan, FinestKeptLevelKeepsWholeLevelsUntilTheBudgetIsPassed) {
  const SiftLevelCounts counts{{-1, 30}, {0, 20}, {1, 10}};
  // Level 1 (10), then 0 (30): 30 > 25 passes it, so -1 is dropped.
  EXPECT_EQ(SiftFinestKeptLevel(0, counts, 25), 0);
  // 10 + 20 + 30 = 60 never passes 60: every level, and the octave does
  // not pass the budget.
  EXPECT_EQ(SiftFinestKeptLevel(0, counts, 60), INT_MIN);
  // 50 before the octave: level 1 (60 > 55) is the last one kept.
  EXPECT_EQ(SiftFinestKeptLevel(50, counts, 55), 1);
  // Already past it: no level of this octave is kept.
  EXPECT_EQ(SiftFinestKeptLevel(100, counts, 55), INT_MAX);
}

TEST(SiftPlan, MissedLevelsAreTheKeptOnesBelowTheGuess) {
  const SiftLevelCounts counts{{-1, 30}, {0, 20}, {1, 10}};
  // Described from 1 on, kept from -1: levels -1 and 0 are owed.
  const SiftLevelRange missed = SiftMissedLevels(counts, -1, 1);
  EXPECT_EQ(missed.from, -1);
  EXPECT_EQ(missed.to, 1);
  EXPECT_EQ(SiftDetectionsIn(counts, missed), 50u);
  // The guess was fine enough, or too fine: nothing owed.
  EXPECT_TRUE(SiftMissedLevels(counts, 1, 1).empty());
  EXPECT_TRUE(SiftMissedLevels(counts, 1, -1).empty());
  // No guess (described from INT_MIN): nothing owed.
  EXPECT_TRUE(SiftMissedLevels(counts, INT_MIN, INT_MIN).empty());
  // Owed levels without detections are not worth a pass.
  EXPECT_TRUE(SiftMissedLevels({{1, 10}}, -1, 1).empty());
}

TEST(SiftPlan, CoarsestFirstStopsAtTheOctaveThatPassesTheBudget) {
  // Three octaves; index 2 the coarsest.
  const std::vector<SiftLevelCounts> octaves{
      {{-1, 100}, {0, 100}}, {{-1, 40}, {0, 30}}, {{0, 20}}};
  std::vector<std::pair<int, size_t>> calls;  // (octave, coarser)
  std::vector<int> froms;
  const auto detect = [&](int o, size_t coarser, int from) {
    calls.push_back({o, coarser});
    froms.push_back(from);
    return octaves[o];
  };
  // 20 + 30 + 40 = 90 > 80 in octave 1, at its level -1.
  SiftBudgetCut cut =
      DetectSiftOctavesCoarsestFirst(3, 80, SiftBudgetCut{1, 0}, detect);
  EXPECT_EQ(cut.octave, 1);
  EXPECT_EQ(cut.level, -1);
  ASSERT_EQ(calls.size(), 2u);
  EXPECT_EQ(calls[0], std::make_pair(2, size_t{0}));
  EXPECT_EQ(calls[1], std::make_pair(1, size_t{20}));
  // The guessed octave is described from the guess's level, the others
  // from the level their counts keep.
  EXPECT_EQ(froms, (std::vector<int>{INT_MIN, 0}));

  // A budget no octave passes: every octave, the finest last, all kept.
  calls.clear();
  froms.clear();
  cut = DetectSiftOctavesCoarsestFirst(3, 1000, SiftBudgetCut{}, detect);
  EXPECT_EQ(cut.octave, 0);
  EXPECT_EQ(cut.level, INT_MIN);
  ASSERT_EQ(calls.size(), 3u);
  EXPECT_EQ(calls[2], std::make_pair(0, size_t{90}));
}

TEST(SiftPlan, AnOctaveFromAGuessIsDescribedInOneOrTwoPasses) {
  const SiftLevelCounts counts{{-1, 40}, {0, 30}, {1, 20}};
  std::vector<std::pair<int, int>> passes;  // described levels [from, to)
  std::vector<bool> counted;
  const auto pass = [&](const SiftLevelChoice& levels, SiftLevelCounts* out) {
    const SiftLevelRange chosen = levels(counts);  // a tile holding them all
    passes.push_back({chosen.from, chosen.to});
    counted.push_back(out != nullptr);
    if (out) *out = counts;
  };
  // Guess 1, budget 25 with 10 before: 10 + 20 = 30 passes it at level 1,
  // so the guess was right and one pass does.
  EXPECT_EQ(DescribeSiftOctave(3, 10, 1, 25, pass), counts);
  EXPECT_EQ(passes, (std::vector<std::pair<int, int>>{{1, INT_MAX}}));
  // Budget 60: kept from -1 (20 + 30 + 40 = 90 > 60 only there), so a
  // second pass describes -1 and 0, counting nothing.
  passes.clear();
  counted.clear();
  EXPECT_EQ(DescribeSiftOctave(3, 0, 1, 60, pass), counts);
  EXPECT_EQ(passes, (std::vector<std::pair<int, int>>{{1, INT_MAX}, {-1, 1}}));
  EXPECT_EQ(counted, (std::vector<bool>{true, false}));
}

TEST(SiftPlan, AnOctaveInOneTileIsDescribedFromItsOwnCounts) {
  const SiftLevelCounts counts{{-1, 40}, {0, 30}, {1, 20}};
  std::vector<std::pair<int, int>> passes;
  const auto pass = [&](const SiftLevelChoice& levels, SiftLevelCounts* out) {
    const SiftLevelRange chosen = levels(counts);
    passes.push_back({chosen.from, chosen.to});
    ASSERT_NE(out, nullptr);
    *out = counts;
  };
  // Whatever the guess (here 1, too coarse), one pass, from the level its
  // counts keep: 20 + 30 + 40 = 90 > 60 at -1.
  EXPECT_EQ(DescribeSiftOctave(1, 0, 1, 60, pass), counts);
  EXPECT_EQ(passes, (std::vector<std::pair<int, int>>{{-1, INT_MAX}}));
  // 50 before and a budget of 55: level 1 alone (70 > 55).
  passes.clear();
  EXPECT_EQ(DescribeSiftOctave(1, 50, INT_MIN, 55, pass), counts);
  EXPECT_EQ(passes, (std::vector<std::pair<int, int>>{{1, INT_MAX}}));
}

}  // namespace
}  // namespace obsfm
