# Code only tests and benchmarks use; the obsfm program never links it.
# obsfm_testing holds what the low modules' tests use, so that they link no
# mapper; obsfm_testing_sfm the synthetic SfM scenes the mappers' tests use.
obsfm_add_library(obsfm_testing
  SRCS polygon_reference.cc synthetic_descriptors.cc database_contents.cc
  DEPS obsfm_scene obsfm_geometry Boost::headers GTest::gtest SQLite::SQLite3)
obsfm_add_library(obsfm_testing_sfm
  SRCS synthetic_scene.cc
  DEPS obsfm_testing obsfm_sfm)

# The main of every test program: skips read as skipped (exit 77).
add_library(obsfm_gtest_main STATIC gtest_main.cc)
target_link_libraries(obsfm_gtest_main PUBLIC GTest::gtest)
