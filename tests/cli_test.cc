// End-to-end tests of the obsfm executable: exit codes, the one-line error
// format, and that bad input writes nothing.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "obsfm/testing/test_dir.h"
#include "test_command.h"

namespace fs = std::filesystem;

namespace {

using Result = obsfm::CommandResult;

Result RunObsfm(const std::string& args) {
  return obsfm::RunCommand(std::string(OBSFM_BINARY) + " " + args);
}

class CliTest : public ::testing::Test {
 protected:
  std::string Write(const std::string& name, const std::string& content) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << content;
    return path;
  }

  obsfm::ScopedTestDir dir_;
};

const char* kRig = R"({"cameras": [{"id": "N", "width": 600, "height": 400,
  "focal_px": 500}], "ground_elevation": 0})";

TEST_F(CliTest, EverySubcommandHasHelp) {
  for (const char* sub :
       {"pairs", "extract", "match", "map", "run", "demo", "eval", "devices"}) {
    const Result r = RunObsfm(std::string(sub) + " --help");
    EXPECT_EQ(r.code, 0) << sub << ": " << r.out;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub;
  }
  EXPECT_EQ(RunObsfm("--help").code, 0);
}

TEST_F(CliTest, DevicesListsBackendsAndSurvivesMissingLoaders) {
  const Result r = RunObsfm("devices");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("native CPU code"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("auto: "), std::string::npos) << r.out;
  // Without the Vulkan and OpenCL loaders obsfm still runs and says why.
  const Result none = obsfm::RunCommand(
      "OBSFM_VULKAN_LOADER=/nonexistent/libvulkan.so.1 "
      "OBSFM_OPENCL_LOADER=/nonexistent/libOpenCL.so.1 " +
      std::string(OBSFM_BINARY) + " devices");
  ASSERT_EQ(none.code, 0) << none.out;
  EXPECT_NE(none.out.find("vulkan: unavailable: cannot load the Vulkan "
                          "loader /nonexistent/libvulkan.so.1"),
            std::string::npos)
      << none.out;
  EXPECT_NE(none.out.find("opencl: unavailable: cannot load the OpenCL ICD "
                          "loader /nonexistent/libOpenCL.so.1"),
            std::string::npos)
      << none.out;
  EXPECT_NE(none.out.find("auto: cpu"), std::string::npos) << none.out;
  // Built in, but with no device here: not listed as where the work runs.
  for (const char* what : {"image operations", "SIFT", "matching"}) {
    EXPECT_NE(none.out.find(std::string(what) +
                            ": on cpu (vulkan, opencl: no device here); "
                            "auto: cpu (no GPU)"),
              std::string::npos)
        << none.out;
  }
}

TEST_F(CliTest, UnknownFlagsAndMissingArgumentsAreErrors) {
  Result r = RunObsfm("pairs --bogus");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out.rfind("error: ", 0), 0u) << r.out;
  r = RunObsfm("pairs --pos x.csv");
  EXPECT_EQ(r.code, 2);
  r = RunObsfm("pairs --pos " + Write("p.csv", "image,x,y,z\na,0,0,100\n") +
               " --rig " + Write("r.json", kRig) + " --out " +
               (dir_ / "o").string() + " --method fastest");
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(dir_ / "o"));
  EXPECT_EQ(RunObsfm("").code, 2);
}

TEST_F(CliTest, PairsReportsImagesAndExtent) {
  const std::string pos = Write("p.csv",
                                "image,x,y,z,yaw,pitch,roll\n"
                                "a,0,0,100,0,0,0\n"
                                "b,0,20,100,0,0,0\n");
  const fs::path out = dir_ / "out";
  const Result r = RunObsfm("pairs --pos " + pos + " --rig " +
                            Write("r.json", kRig) + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("images: 2 (2 exposures, 1 rig camera)"),
            std::string::npos)
      << r.out;
  // 120 m x 80 m footprints, 20 m apart along north: 120 x 100 m.
  EXPECT_NE(r.out.find("footprint extent: 120.0 m x 100.0 m"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(fs::exists(out / "footprints.csv"));
  // Two overlapping images: one pair, whatever the method.
  EXPECT_NE(
      r.out.find("pairs: full-tcn 1, reduced-tcn 1, mst 1, mst-expansion 1"),
      std::string::npos)
      << r.out;
  std::ifstream pairs(out / "pairs.txt");
  std::string line;
  std::getline(pairs, line);
  EXPECT_EQ(line, "a b");
  EXPECT_TRUE(fs::exists(out / "pairs.json"));
  EXPECT_TRUE(fs::exists(out / "graph_mst_expansion.svg"));
}

TEST_F(CliTest, PairsMethodsAndNoSdc) {
  const fs::path sim = dir_ / "sim";
  const std::string cmd =
      std::string(OBSFM_SIMULATOR) +
      " --preset site3 --strips 3 --exposures-per-strip 6 --out " +
      sim.string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string in = " --pos " + (sim / "pos.csv").string() + " --rig " +
                         (sim / "rig.json").string() + " --out ";
  Result r = RunObsfm("pairs" + in + (dir_ / "a").string() + " --method knn");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("selected (knn)"), std::string::npos) << r.out;
  r = RunObsfm("pairs" + in + (dir_ / "b").string() +
               " --no-sdc --method exhaustive");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("exhaustive test"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("selected (exhaustive): 4005 pairs"), std::string::npos)
      << r.out;  // 90 images
  r = RunObsfm("pairs" + in + (dir_ / "c").string() + " --overlap-ratio 2");
  EXPECT_EQ(r.code, 2);
  // The flag's range is the library's rule (SrcInterTestOptions::Check).
  EXPECT_NE(r.out.find("--overlap-ratio: overlap_ratio (R_o) must lie in "
                       "[0, 1]"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "c"));
}

TEST_F(CliTest, BadInputIsOneLineWithFileAndLineAndWritesNothing) {
  const std::string rig = Write("r.json", kRig);
  struct Case {
    std::string pos, expected;
  } cases[] = {
      {"image,x,y,z\na,0,0\n", "p.csv:2: expected 4 columns"},
      {"image,x,y,z\na,0,0,100,5\n", "p.csv:2: expected 4 columns"},
      {"image,x,y,z\na,0,zero,100\n", "p.csv:2: column \"y\""},
      {"image,x,y,z\na,0,nan,100\n", "p.csv:2: column \"y\""},
      {"image,lat,lon,alt\na,95,0,100\n", "p.csv:2: latitude 95"},
      {"image,x,y,z\na,0,0,100\na,1,1,100\n", "p.csv:3: duplicate image"},
      {"image,x,y,z,camera\na,0,0,100,Q\n", "p.csv:2: unknown rig camera"},
  };
  for (const Case& c : cases) {
    const std::string pos = Write("p.csv", c.pos);
    const fs::path out = dir_ / "out";
    const Result r = RunObsfm("pairs --pos " + pos + " --rig " + rig +
                              " --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_EQ(r.out.rfind("error: ", 0), 0u) << r.out;
    EXPECT_NE(r.out.find(c.expected), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    EXPECT_FALSE(fs::exists(out)) << c.pos;
  }
  // A POS image missing from the folder, and an unreadable rig file.
  fs::create_directories(dir_ / "images");
  std::ofstream(dir_ / "images" / "a.jpg") << "x";
  Result r =
      RunObsfm("pairs --pos " +
               Write("p.csv", "image,x,y,z\na.jpg,0,0,100\nb.jpg,0,1,100\n") +
               " --rig " + rig + " --images " + (dir_ / "images").string() +
               " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("p.csv:3: image \"b.jpg\" is not in the image folder"),
            std::string::npos)
      << r.out;
  r = RunObsfm("pairs --pos " + Write("p.csv", "image,x,y,z\na,0,0,100\n") +
               " --rig " + Write("bad.json", "{\n\"cameras\": [\n}") +
               " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("bad.json:3: invalid JSON"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(CliTest, SimulatorWritesFilesThatPairsReads) {
  const fs::path sim = dir_ / "sim";
  const std::string cmd =
      std::string(OBSFM_SIMULATOR) +
      " --preset site3 --strips 3 --exposures-per-strip 4 --out " +
      sim.string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const Result r = RunObsfm("pairs --pos " + (sim / "pos.csv").string() +
                            " --rig " + (sim / "rig.json").string() +
                            " --out " + (dir_ / "out").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("images: 60 (12 exposures, 5 rig cameras)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("ground plane: z = 30.00 m (rig)"), std::string::npos)
      << r.out;
}

}  // namespace
