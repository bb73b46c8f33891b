// The main of every obsfm test program. A program whose tests all passed
// but some skipped (a missing dependency: COLMAP, Chromium, a Vulkan or
// OpenCL driver) exits with kSkipExitCode, which CTest's SKIP_RETURN_CODE
// shows as skipped rather than passed; with OBSFM_FAIL_ON_SKIP=1 (set by
// .ci/run) such a skip fails the program instead.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

constexpr int kSkipExitCode = 77;  // CMake's obsfm_add_test uses the same

bool FailOnSkip() {
  const char* value = std::getenv("OBSFM_FAIL_ON_SKIP");
  return value != nullptr && *value != 0 && std::string(value) != "0";
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  const int result = RUN_ALL_TESTS();
  const int skipped = ::testing::UnitTest::GetInstance()->skipped_test_count();
  if (result != 0 || skipped == 0) return result;
  if (FailOnSkip()) {
    std::fprintf(stderr,
                 "%d test(s) skipped and OBSFM_FAIL_ON_SKIP is set: failing\n",
                 skipped);
    return 1;
  }
  std::fprintf(stderr, "%d test(s) skipped: reported as skipped\n", skipped);
  return kSkipExitCode;
}
