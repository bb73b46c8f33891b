// `obsfm map` writing its model onto a file system that fills up: the
// error says so by name, the model written before is left whole (no half
// of the new one beside it, no temporary files), and with space again the
// same command completes. The small file system is a tmpfs mounted in a
// mount namespace of the test's own (unshare), so nothing outside sees it.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "obsfm/testing/test_dir.h"
#include "obsfm/util/text_file.h"
#include "test_command.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

std::string Read(const fs::path& path) {
  return fs::exists(path) ? ReadFileBytes(path.string()) : "(missing)";
}

TEST(FullDisk, MapKeepsTheLastModelWholeAndSaysNoSpaceIsLeft) {
  ScopedTestDir dir;
  const fs::path img = dir / "img";
  fs::create_directories(img);
  for (int i = 18; i <= 22; ++i) {
    const std::string name = fmt::format("DJI_00{}.JPG", i);
    fs::copy_file(kImages + "/" + name, img / name);
  }
  const std::string binary = OBSFM_BINARY;
  const CommandResult run =
      RunCommand(fmt::format("{} -v 0 run --progress 0 --images {} --out {}",
                             binary, img.string(), (dir / "ws").string()));
  ASSERT_EQ(run.code, 0) << run.out;

  // One shell in the namespace: map, fill the disk, map again, free it,
  // map again; what each saw is written outside the mount.
  const fs::path small = dir / "small", d = dir.path();
  fs::create_directories(small);
  const std::string map = fmt::format(
      "{} -v 0 map --images {} --database {} --out {}/out", binary,
      img.string(), (dir / "ws" / "database.db").string(), small.string());
  const std::string script = fmt::format(
      "mount -t tmpfs -o size=6m tmpfs {s} || exit 90\n"
      "{m} > {d}/first.txt 2>&1; echo $? > {d}/first.rc\n"
      "for f in cameras images points3D; do\n"
      "  echo '# first' >> {s}/out/sparse/$f.txt; done\n"
      "cp {s}/out/sparse/images.txt {d}/images_before.txt\n"
      // Room for the small files, not for the model's 2D points.
      "free=$(df -k --output=avail {s} | tail -n 1)\n"
      "head -c $(( (free - 100) * 1024 )) /dev/zero > {s}/filler\n"
      "{m} > {d}/full.txt 2>&1; echo $? > {d}/full.rc\n"
      "cp {s}/out/sparse/images.txt {d}/images_after.txt\n"
      "tail -q -n 1 {s}/out/sparse/cameras.txt {s}/out/sparse/images.txt "
      "{s}/out/sparse/points3D.txt > {d}/last_lines.txt\n"
      "(cd {s} && find . | sort) > {d}/files_full.txt\n"
      "rm {s}/filler\n"
      "{m} > {d}/again.txt 2>&1; echo $? > {d}/again.rc\n"
      "(cd {s} && find . | sort) > {d}/files_again.txt\n",
      fmt::arg("s", small.string()), fmt::arg("m", map),
      fmt::arg("d", d.string()));
  std::ofstream(d / "script.sh") << script;
  // Root mounts in a mount namespace; any other user in a user namespace.
  const CommandResult ns =
      RunCommand(fmt::format("unshare {} sh {}", geteuid() == 0 ? "-m" : "-rm",
                             (d / "script.sh").string()));
  ASSERT_EQ(ns.code, 0) << "unshare and mount of a small tmpfs: " << ns.out;

  EXPECT_EQ(Read(d / "first.rc"), "0\n") << Read(d / "first.txt");
  EXPECT_EQ(Read(d / "full.rc"), "1\n") << Read(d / "full.txt");
  const std::string full = Read(d / "full.txt");
  EXPECT_NE(full.find("No space left on device"), std::string::npos) << full;
  EXPECT_EQ(std::count(full.begin(), full.end(), '\n'), 1) << full;
  // The model of the first mapping, whole; nothing half-written beside it.
  EXPECT_EQ(Read(d / "images_after.txt"), Read(d / "images_before.txt"));
  EXPECT_EQ(Read(d / "last_lines.txt"), "# first\n# first\n# first\n");
  const std::string files = Read(d / "files_full.txt");
  EXPECT_EQ(files.find(".new"), std::string::npos) << files;
  EXPECT_EQ(files.find(".tmp"), std::string::npos) << files;
  EXPECT_NE(files.find("./out/sparse/points3D.bin"), std::string::npos)
      << files;

  EXPECT_EQ(Read(d / "again.rc"), "0\n") << Read(d / "again.txt");
  EXPECT_NE(Read(d / "again.txt").find("wrote "), std::string::npos);
  const std::string again = Read(d / "files_again.txt");
  EXPECT_EQ(again.find(".new"), std::string::npos) << again;
  EXPECT_NE(again.find("./out/summary.json"), std::string::npos) << again;
}

}  // namespace
}  // namespace obsfm
