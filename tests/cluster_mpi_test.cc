// `mpirun -np N obsfm run` on a rendered block: 1, 2 and 3 ranks give the
// database and the model of a plain run; a rank killed with SIGKILL in the
// middle of matching fails the run with a message naming it, and a rerun
// (with another number of ranks) ends with the plain run's database. Every
// command ends on every rank, after its work and after a bad flag; a rank
// that fails before it serves fails the run at once, named on rank 0.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>
#include <utility>
#include <vector>

#include "obsfm/testing/database_contents.h"
#include "obsfm/util/text_file.h"
#include "summary_compare.h"
#include "test_command.h"

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace obsfm {
namespace {

const std::string kObsfm = OBSFM_BINARY;

class ClusterMpiTest : public ::testing::Test {
 protected:
  void SetUp() override {
#ifndef OBSFM_HAVE_MPI
    GTEST_SKIP() << "obsfm was built without MPI (OBSFM_MPI off)";
#endif
    if (RunCommand("mpirun --version").code != 0) {
      GTEST_SKIP() << "no mpirun (Debian: openmpi-bin)";
    }
    // Open MPI's shared-memory copies need ptrace rights a container may
    // not give; the plain copy works everywhere.
    setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 0);
    root_ = fs::temp_directory_path() / fmt::format("obsfm_mpi_{}", getpid());
    fs::remove_all(root_);
  }
  void TearDown() override {
    if (!root_.empty()) fs::remove_all(root_);
  }

  // A rendered block of strips x exposures five-camera exposures.
  fs::path Block(int strips, int exposures) {
    const fs::path out = root_ / fmt::format("demo{}x{}", strips, exposures);
    const CommandResult demo = RunCommand(fmt::format(
        "{} -v 0 demo --strips {} --exposures {} --width 480 --height 360 "
        "--progress 0 --out {}",
        kObsfm, strips, exposures, out.string()));
    EXPECT_EQ(demo.code, 0) << demo.out;
    return out / "block";
  }
  // `obsfm run` on the block, under mpirun with `ranks` (0: plain).
  static std::string RunLine(const fs::path& block, const fs::path& out,
                             int ranks) {
    const std::string run = fmt::format(
        "{} -v 0 run --progress 0 --threads 1 --images {} --pos {} --rig {} "
        "--out {}",
        kObsfm, (block / "images").string(), (block / "pos.csv").string(),
        (block / "rig.json").string(), out.string());
    if (ranks == 0) return run;
    return fmt::format("mpirun --oversubscribe --allow-run-as-root -np {} {}",
                       ranks, run);
  }
  static Json Summary(const fs::path& workspace) {
    return Comparable(
        Json::parse(ReadFileBytes((workspace / "summary.json").string())));
  }
  static std::string Db(const fs::path& workspace) {
    return (workspace / "database.db").string();
  }
  fs::path root_;
};

TEST_F(ClusterMpiTest, OneTwoAndThreeRanksGiveThePlainRunsDatabaseAndModel) {
  const fs::path block = Block(2, 2);
  const fs::path plain = root_ / "plain";
  const CommandResult reference = RunCommand(RunLine(block, plain, 0));
  ASSERT_EQ(reference.code, 0) << reference.out;
  const Json expected = Summary(plain);
  ASSERT_GT(expected.at("models").at(0).at("images").get<int>(), 10);
  for (const int ranks : {1, 2, 3}) {
    const fs::path out = root_ / fmt::format("np{}", ranks);
    const CommandResult r = RunCommand(RunLine(block, out, ranks));
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(DatabaseDifference(Db(plain), Db(out)), "") << ranks << " ranks";
    // Two or three ranks did the work (one is a plain run).
    const Json summary =
        Json::parse(ReadFileBytes((out / "summary.json").string()));
    EXPECT_EQ(summary.contains("cluster"), ranks > 1) << ranks;
    if (ranks > 1) {
      EXPECT_EQ(summary["cluster"]["match"]["workers"].get<int>(), ranks);
    }
    EXPECT_EQ(Difference(expected, Summary(out), ""), "") << ranks << " ranks";
  }
  // The comparison sees a difference: a database without its matches.
  const fs::path cut = root_ / "cut.db";
  fs::copy_file(Db(plain), cut);
  ASSERT_EQ(
      RunCommand("sqlite3 " + cut.string() +
                 " 'DELETE FROM two_view_geometries WHERE pair_id = (SELECT "
                 "MIN(pair_id) FROM two_view_geometries)'")
          .code,
      0);
  EXPECT_NE(DatabaseDifference(Db(plain), cut.string()), "");
}

// The pid of rank `rank` of the run writing to `workspace` (0: none yet).
pid_t RankPid(const fs::path& workspace, int rank) {
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string pid = entry.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream cmdline(entry.path() / "cmdline"),
        environ(entry.path() / "environ");
    const std::string args((std::istreambuf_iterator<char>(cmdline)), {});
    const std::string env((std::istreambuf_iterator<char>(environ)), {});
    if (args.rfind(kObsfm, 0) == 0 &&
        args.find(workspace.string()) != std::string::npos &&
        env.find(fmt::format("OMPI_COMM_WORLD_RANK={}", rank) + '\0') !=
            std::string::npos) {
      return std::stoi(pid);
    }
  }
  return 0;
}

TEST_F(ClusterMpiTest, ARankKilledInMatchingFailsTheRunAndARerunFinishesIt) {
  const fs::path block = Block(3, 3);
  const fs::path plain = root_ / "plain";
  const CommandResult reference = RunCommand(RunLine(block, plain, 0));
  ASSERT_EQ(reference.code, 0) << reference.out;

  const fs::path killed = root_ / "killed";
  CommandResult run;
  std::thread mpirun([&] { run = RunCommand(RunLine(block, killed, 2)); });
  // Rank 1 goes as soon as the extraction is recorded done: matching the
  // block's pairs (76) takes a second on two cores.
  bool sent = false;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::minutes(3);
  while (!sent && std::chrono::steady_clock::now() < deadline) {
    if (DoneStages(killed).count("extract")) {
      if (const pid_t pid = RankPid(killed, 1)) {
        sent = kill(pid, SIGKILL) == 0;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  mpirun.join();
  ASSERT_TRUE(sent) << run.out;
  EXPECT_NE(run.code, 0) << run.out;
  EXPECT_NE(run.out.find("rank 1"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("signal 9"), std::string::npos) << run.out;
  // Rank 0, stopped by mpirun, says what is kept.
  EXPECT_NE(run.out.find("rerun the same command"), std::string::npos)
      << run.out;
  EXPECT_FALSE(DoneStages(killed).count("match")) << "killed after matching";
  EXPECT_NE(DatabaseDifference(Db(plain), Db(killed)), "");

  const CommandResult rerun = RunCommand(RunLine(block, killed, 3));
  ASSERT_EQ(rerun.code, 0) << rerun.out;
  EXPECT_EQ(DatabaseDifference(Db(plain), Db(killed)), "");
  EXPECT_EQ(Difference(Summary(plain), Summary(killed), ""), "");
}

// `obsfm ARGS` under mpirun with `ranks`, killed after `limit_s`: a
// command that has not ended by then hangs.
CommandResult Mpirun(int ranks, const std::string& args, int limit_s = 120) {
  return RunCommand(fmt::format(
      "timeout -k 5 {} mpirun --oversubscribe --allow-run-as-root -np {} {}",
      limit_s, ranks, args));
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos;
       at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

TEST_F(ClusterMpiTest, EveryCommandEndsOnEveryRankAfterWorkAndAfterABadFlag) {
  const fs::path block = Block(2, 2);
  const std::string images = (block / "images").string();
  const std::string priors =
      fmt::format("--pos {} --rig {}", (block / "pos.csv").string(),
                  (block / "rig.json").string());
  const std::string small =
      "--strips 2 --exposures 2 --width 320 "
      "--height 240 --progress 0";
  for (const int ranks : {2, 3}) {
    const fs::path ws = root_ / fmt::format("np{}", ranks);
    const std::string db = (ws / "database.db").string();
    const std::string o = kObsfm + " -v 0 ";
    const std::vector<std::pair<std::string, std::string>> commands = {
        {"pairs", fmt::format("--images {} {} --out {}", images, priors,
                              (ws / "pairs").string())},
        {"extract", fmt::format("--threads 1 --images {} {} "
                                "--database {}",
                                images, priors, db)},
        {"match", fmt::format("--threads 1 --database {} "
                              "--pairs {}",
                              db, (ws / "pairs" / "pairs.txt").string())},
        {"map", fmt::format("--threads 1 --images {} --database {} --out {}",
                            images, db, (ws / "map").string())},
        {"run", fmt::format("--progress 0 --threads 1 --images {} {} --out {}",
                            images, priors, (ws / "run").string())},
        {"demo", fmt::format("{} --out {}", small, (ws / "demo").string())},
        {"eval", fmt::format("{} --methods mst --out {}", small,
                             (ws / "eval").string())},
        {"devices", ""},
    };
    // Each command's inputs are its predecessors' outputs.
    for (const auto& [command, args] : commands) {
      const CommandResult done = Mpirun(ranks, o + command + " " + args);
      EXPECT_EQ(done.code, 0)
          << ranks << " ranks, " << command << ": " << done.out;
      const CommandResult bad =
          Mpirun(ranks, o + command + " --no-such-flag " + args, 60);
      EXPECT_NE(bad.code, 124) << ranks << " ranks, " << command << " hung";
      EXPECT_EQ(bad.code, 2) << bad.out;
      // Said once, by rank 0.
      EXPECT_EQ(Count(bad.out, "error: "), 1u) << bad.out;
      EXPECT_NE(bad.out.find("--no-such-flag"), std::string::npos) << bad.out;
    }
    EXPECT_TRUE(fs::exists(ws / "map" / "summary.json")) << ranks;
    EXPECT_TRUE(fs::exists(ws / "run" / "summary.json")) << ranks;
  }
}

TEST_F(ClusterMpiTest, ARankThatCannotSeeTheImagesFailsTheRunAtOnceByName) {
  const fs::path block = Block(2, 2);
  const fs::path ws = root_ / "ws";
  const std::string run = fmt::format(
      "{} -v 0 run --progress 0 --threads 1 --pos {} --rig {} --out {}", kObsfm,
      (block / "pos.csv").string(), (block / "rig.json").string(), ws.string());
  // Rank 1 is given a folder its node does not have.
  const std::string missing = (root_ / "not-on-this-node").string();
  const CommandResult failed =
      Mpirun(2,
             fmt::format("sh -c 'if [ \"$OMPI_COMM_WORLD_RANK\" = 1 ]; then "
                         "exec {} --images {}; else exec {} --images {}; fi'",
                         run, missing, run, (block / "images").string()),
             60);
  EXPECT_NE(failed.code, 124) << "hung: " << failed.out;
  EXPECT_NE(failed.code, 0) << failed.out;
  EXPECT_NE(failed.out.find("worker 1"), std::string::npos) << failed.out;
  EXPECT_NE(failed.out.find(missing), std::string::npos) << failed.out;
  EXPECT_FALSE(DoneStages(ws).count("extract")) << failed.out;

  const CommandResult rerun =
      Mpirun(2, run + " --images " + (block / "images").string());
  ASSERT_EQ(rerun.code, 0) << rerun.out;
  EXPECT_TRUE(DoneStages(ws).count("report")) << rerun.out;
}

TEST_F(ClusterMpiTest, RanksStartedWithOtherSettingsAreRefusedBeforeAnyWork) {
  const fs::path block = Block(2, 2);
  const fs::path db = root_ / "database.db";
  const std::string extract = fmt::format(
      "{} -v 0 extract --threads 1 --images {} --pos {} --rig {} --database {}",
      kObsfm, (block / "images").string(), (block / "pos.csv").string(),
      (block / "rig.json").string(), db.string());
  const CommandResult mixed =
      Mpirun(3,
             fmt::format("sh -c 'if [ \"$OMPI_COMM_WORLD_RANK\" = 2 ]; then "
                         "exec {} --max-features 100; else exec {}; fi'",
                         extract, extract),
             60);
  EXPECT_NE(mixed.code, 124) << "hung: " << mixed.out;
  EXPECT_NE(mixed.code, 0) << mixed.out;
  EXPECT_NE(mixed.out.find("cluster worker 2 runs with other settings than "
                           "worker 0 (max_features 8192 -> 100)"),
            std::string::npos)
      << mixed.out;
  const CommandResult keypoints = RunCommand(
      "sqlite3 " + db.string() + " 'SELECT COUNT(*) FROM keypoints'");
  EXPECT_EQ(keypoints.out, "0\n") << "features were written";
}

}  // namespace
}  // namespace obsfm
