// `obsfm run` killed with SIGKILL in each of its stages in turn (priors,
// pairs, extract, match, map, report), halfway through the stage's time in
// an uninterrupted run, each rerun going on from what the killed one left:
// the last rerun's summary must be the one of a run never interrupted, and
// a kill that misses a stage long enough to hit (it ended first, or the
// stage was done) fails the test.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "obsfm/util/text_file.h"
#include "summary_compare.h"
#include "test_command.h"

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace obsfm {
namespace {

const std::string kObsfm = OBSFM_BINARY;
const std::vector<std::string> kStages = {"priors", "pairs", "extract",
                                          "match",  "map",   "report"};

class RunKillTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ =
        fs::temp_directory_path() / fmt::format("obsfm_run_kill_{}", getpid());
    fs::remove_all(root_);
    // A small rendered block (the demo's inputs; its own run is not used).
    const CommandResult demo =
        RunCommand(kObsfm +
                   " -v 0 demo --strips 2 --exposures 2 --width 480 "
                   "--height 360 --progress 0 --out " +
                   root_.string());
    ASSERT_EQ(demo.code, 0) << demo.out;
  }
  void TearDown() override { fs::remove_all(root_); }

  std::string RunCommandLine(const fs::path& out) const {
    const fs::path b = root_ / "block";
    return fmt::format(
        "{} -v 0 run --progress 0 --threads 1 --images {} --pos {} --rig {} "
        "--gcp {} --truth {} --truth-rig {} --out {}",
        kObsfm, (b / "images").string(), (b / "pos.csv").string(),
        (b / "rig.json").string(), (b / "gcp_list.txt").string(),
        (b / "truth.csv").string(), (b / "truth_rig.json").string(),
        out.string());
  }

  fs::path root_;
};

TEST_F(RunKillTest, KilledInEveryStageTheRerunsEndAsAnUninterruptedRun) {
  const fs::path reference = root_ / "reference";
  const CommandResult whole = RunCommand(RunCommandLine(reference));
  ASSERT_EQ(whole.code, 0) << whole.out;
  const Json expected =
      Json::parse(ReadFileBytes((reference / "summary.json").string()));
  const Json& stage_seconds = expected.at("timings_s");

  // Stages shorter than this (reading the priors, selecting the pairs,
  // writing the report) can end between two looks at the workspace or
  // within a loaded machine's scheduling delay; they are killed at their
  // start and a miss is only reported.
  constexpr double kMinHittableSeconds = 0.2;
  const fs::path workspace = root_ / "killed";
  for (size_t k = 0; k < kStages.size(); ++k) {
    const std::string& stage = kStages[k];
    const double seconds = stage_seconds.value(stage, 0.0);
    const bool hittable = seconds >= kMinHittableSeconds;
    if (DoneStages(workspace).count(stage)) {
      std::printf("stage %s: done by an earlier run before its kill\n",
                  stage.c_str());
      EXPECT_FALSE(hittable) << "stage " << stage << " was never killed";
      continue;
    }
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string command =
          "exec " + RunCommandLine(workspace) + " > /dev/null 2>&1";
      execl("/bin/sh", "sh", "-c", command.c_str(), nullptr);
      _exit(127);
    }
    // Until the stage before is done (this rerun skips it), then a quarter
    // of the stage's reference time: on a loaded machine a stage may run
    // faster than it did in the reference, and a kill later in it misses.
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::minutes(5);
    // A run that ends first (done, or failed) ends the wait at once.
    int status = 0;
    bool ended = false;
    while (k > 0 && !DoneStages(workspace).count(kStages[k - 1]) &&
           std::chrono::steady_clock::now() < deadline &&
           !(ended = waitpid(pid, &status, WNOHANG) == pid)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    const int delay_ms =
        hittable && !ended ? static_cast<int>(seconds * 250) : 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    if (!ended) {
      ::kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
    }
    const bool killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    const bool in_stage = killed && !DoneStages(workspace).count(stage);
    std::printf("stage %s (%.2f s in the reference): killed %d ms in%s\n",
                stage.c_str(), seconds, delay_ms,
                in_stage ? ""
                : killed ? " (after the stage was done)"
                         : " (it had already ended)");
    if (hittable) {
      EXPECT_TRUE(in_stage) << "the kill missed stage " << stage;
    }
  }
  const CommandResult last = RunCommand(RunCommandLine(workspace));
  ASSERT_EQ(last.code, 0) << last.out;
  const Json got =
      Json::parse(ReadFileBytes((workspace / "summary.json").string()));
  EXPECT_EQ(Difference(Comparable(got), Comparable(expected), ""), "");
  EXPECT_EQ(got["images_oriented"], expected["images_oriented"]);
  EXPECT_GT(got["images_oriented"].get<int>(), 0);
}

}  // namespace
}  // namespace obsfm
