#include "obsfm/priors/readout_table.h"

#include <gtest/gtest.h>

namespace obsfm {
namespace {

TEST(ReadoutTable, FindsTheModelWhateverItsCaseAndSpacing) {
  EXPECT_DOUBLE_EQ(*TableReadoutS("DJI", "FC300S"), 0.033);
  EXPECT_DOUBLE_EQ(*TableReadoutS(" dji ", "FC6310 "), 0.033);
  EXPECT_DOUBLE_EQ(*TableReadoutS("DJI", "FC220"), 0.064);
  EXPECT_DOUBLE_EQ(*TableReadoutS("GoPro", "HERO8 Black"), 0.017);
}

TEST(ReadoutTable, UnknownModelsHaveNone) {
  EXPECT_FALSE(TableReadoutS("DJI", "FC300"));
  EXPECT_FALSE(TableReadoutS("Parrot", "Sequoia"));
  EXPECT_FALSE(TableReadoutS("", ""));
}

}  // namespace
}  // namespace obsfm
