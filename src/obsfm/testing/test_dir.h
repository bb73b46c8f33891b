#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace obsfm {

// A fresh folder for the running test, removed when it goes out of scope:
// $TMPDIR/obsfm_<suite>_<test>_<pid> (the pid: the sanitized build runs the
// same tests beside the main one's).
class ScopedTestDir {
 public:
  ScopedTestDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("obsfm_") + info->test_suite_name() + "_" +
                       info->name() + "_" + std::to_string(getpid());
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScopedTestDir() { std::filesystem::remove_all(path_); }
  ScopedTestDir(const ScopedTestDir&) = delete;
  ScopedTestDir& operator=(const ScopedTestDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const {
    return path_ / name;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace obsfm
