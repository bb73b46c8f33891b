#include "obsfm/pipeline/workspace.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "obsfm/testing/test_dir.h"
#include "obsfm/util/error.h"

namespace obsfm {
namespace {

std::string ErrorOf(const std::filesystem::path& folder) {
  try {
    Workspace::Open(folder);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Workspace, ASecondOpenIsRefusedWhileTheFirstHoldsIt) {
  ScopedTestDir dir;
  const auto folder = dir.path() / "ws";
  {
    Workspace first = Workspace::Open(folder);
    first.SetInput("images", "a");
    const std::string error = ErrorOf(folder);
    EXPECT_NE(error.find("is in use by another obsfm (process " +
                         std::to_string(::getpid()) + ")"),
              std::string::npos)
        << error;
    Workspace moved = std::move(first);  // the lock moves with it
    EXPECT_FALSE(ErrorOf(folder).empty());
  }
  // Released with the object (and by the kernel when a process dies).
  Workspace again = Workspace::Open(folder);
  EXPECT_EQ(again.Input("images"), "a");
}

TEST(Workspace, AFolderHoldingOnlyTheLockIsEmpty) {
  ScopedTestDir dir;
  const auto folder = dir.path() / "ws";
  { Workspace::Open(folder); }  // failed before writing its record
  ASSERT_TRUE(std::filesystem::exists(folder / Workspace::kLockName));
  EXPECT_EQ(ErrorOf(folder), "");
  std::ofstream(folder / "notes.txt") << "mine";
  std::filesystem::remove(folder / Workspace::kRecordName);
  EXPECT_NE(ErrorOf(folder).find("is not an obsfm workspace"),
            std::string::npos);
}

TEST(Workspace, BadRecordsAreNamedErrors) {
  ScopedTestDir dir;
  const auto folder = dir.path() / "ws";
  std::filesystem::create_directories(folder);
  for (const auto& [text, expected] :
       std::vector<std::pair<std::string, std::string>>{
           {"[1, 2]", "not a JSON object"},
           {"{\"inputs\": {\"images\": 5}}", "input \"images\" is not text"},
           {"{\"stages\": []}", "\"stages\" is not an object"},
           {"{\"inputs\": ", "not a valid workspace record"},
           {"{\"a\":\n" + std::string(1000, '['),
            "obsfm_run.json:2: JSON nested deeper than 64 levels"}}) {
    std::ofstream(folder / Workspace::kRecordName) << text;
    EXPECT_NE(ErrorOf(folder).find(expected), std::string::npos)
        << ErrorOf(folder);
  }
}

}  // namespace
}  // namespace obsfm
