# Code only tests and benchmarks use; the obsfm program never links it.
obsfm_add_library(obsfm_testing
  SRCS synthetic_scene.cc polygon_reference.cc synthetic_descriptors.cc
       database_contents.cc
  DEPS obsfm_sfm obsfm_geometry Boost::headers GTest::gtest SQLite::SQLite3)

# The main of every test program: skips read as skipped (exit 77).
add_library(obsfm_gtest_main STATIC gtest_main.cc)
target_link_libraries(obsfm_gtest_main PUBLIC GTest::gtest)
