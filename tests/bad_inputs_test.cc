// Bad and hostile inputs against every subcommand, one table row each: the
// files, the command, the exit code and message expected, and that nothing
// was written where the command refused and no input file was changed.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "obsfm/io/database.h"
#include "obsfm/testing/test_dir.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"
#include "test_command.h"

namespace fs = std::filesystem;

namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

// Inputs that work, for the rows that spoil one thing.
const char* kRig = R"({"cameras": [{"id": "N", "width": 600, "height": 400,
  "focal_px": 500}], "ground_elevation": 0})";
const char* kPos = "image,x,y,z\na,0,0,100\nb,40,0,100\nc,0,40,100\n";
const char* kPosJpg =
    "image,x,y,z\na.jpg,0,0,100\nb.jpg,40,0,100\nc.jpg,0,40,100\n";
const std::string kPairs =
    "pairs --pos {d}/p.csv --rig {d}/r.json --out {d}/out";

std::string Jpeg(int width, int height) {
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(90, 120, 150));
  std::vector<uchar> bytes;
  cv::imencode(".jpg", image, bytes);
  return std::string(bytes.begin(), bytes.end());
}

std::string Original(const std::string& name) {
  return obsfm::ReadFileBytes(kImages + "/" + name);
}

// A Brighton image whose JPEG header declares 30000 x 30000 pixels.
std::string Bomb() {
  std::string jpeg = Original("DJI_0018.JPG");
  const size_t sof = jpeg.find("\xFF\xC0");
  for (size_t k : {sof + 5, sof + 7}) {
    jpeg[k] = '\x75';
    jpeg[k + 1] = '\x30';
  }
  return jpeg;
}

// A JPEG without its APP1 segments (EXIF and XMP): no GPS, no attitude.
std::string WithoutExif(const std::string& jpeg) {
  std::string out = jpeg.substr(0, 2);
  for (size_t pos = 2; pos + 4 <= jpeg.size();) {
    const auto marker = static_cast<uint8_t>(jpeg[pos + 1]);
    if (marker == 0xDA) return out + jpeg.substr(pos);  // the scan
    const size_t length = (size_t{static_cast<uint8_t>(jpeg[pos + 2])} << 8) |
                          static_cast<uint8_t>(jpeg[pos + 3]);
    if (marker != 0xE1) out += jpeg.substr(pos, 2 + length);
    pos += 2 + length;
  }
  return out;
}

// `files` and an empty db.db (flags are checked before it is read).
std::vector<std::pair<std::string, std::string>> WithDb(
    std::vector<std::pair<std::string, std::string>> files) {
  files.push_back({"db.db", ""});
  return files;
}

// Five Brighton images without their EXIF.
std::vector<std::pair<std::string, std::string>> WithoutGps() {
  std::vector<std::pair<std::string, std::string>> files;
  for (int i = 18; i <= 22; ++i) {
    const std::string name = "DJI_00" + std::to_string(i) + ".JPG";
    files.push_back({"img/" + name, WithoutExif(Original(name))});
  }
  return files;
}

// Three good images with GPS beside `extra`.
std::vector<std::pair<std::string, std::string>> Folder(
    const std::string& extra_name, const std::string& extra) {
  std::vector<std::pair<std::string, std::string>> files = {
      {"img/DJI_0018.JPG", Original("DJI_0018.JPG")},
      {"img/DJI_0019.JPG", Original("DJI_0019.JPG")},
      {"img/DJI_0020.JPG", Original("DJI_0020.JPG")}};
  if (!extra_name.empty()) files.push_back({"img/" + extra_name, extra});
  return files;
}

struct Row {
  std::string name;
  std::vector<std::pair<std::string, std::string>> files;  // path: bytes
  std::string args;     // {d}: the row's folder
  int code;             // expected exit code
  std::string message;  // expected in the output
  std::string absent;   // must not exist afterwards (relative), or ""
  std::function<void(const fs::path&)> prepare = nullptr;  // more setup
  // The input put right: the same command then succeeds and says
  // `rerun_message` (a row without it is not rerun).
  std::function<void(const fs::path&)> fix = nullptr;
  std::string rerun_message = "";
};

// SQL on a row's database (the sqlite3 shell: no foreign-key checks, as a
// damaged or hand-edited file has none).
void Sql(const fs::path& d, const std::string& sql) {
  const obsfm::CommandResult r = obsfm::RunCommand(
      "sqlite3 " + (d / "db.db").string() + " \"" + sql + "\"");
  ASSERT_EQ(r.code, 0) << sql << "\n" << r.out;
}

void Obsfm(const fs::path& d, const std::string& args) {
  std::string line = std::string(OBSFM_BINARY) + " -v 0 " + args;
  for (size_t at; (at = line.find("{d}")) != std::string::npos;) {
    line.replace(at, 3, d.string());
  }
  const obsfm::CommandResult r = obsfm::RunCommand(line);
  ASSERT_EQ(r.code, 0) << line << "\n" << r.out;
}

// The three images' features at 320 px, and for `matched` their pairs.
const std::string kExtract =
    "extract --images {d}/img --database {d}/db.db --max-image-size 320";
const std::string kMatch = "match --database {d}/db.db --pairs {d}/pl.txt";
const std::string kMap =
    "map --database {d}/db.db --images {d}/img --out "
    "{d}/out";
const std::string kMapNoImages =
    "map --database {d}/db.db --images {d} --out {d}/out";
const char* kThreePairs =
    "DJI_0018.JPG DJI_0019.JPG\nDJI_0018.JPG DJI_0020.JPG\n"
    "DJI_0019.JPG DJI_0020.JPG\n";
std::function<void(const fs::path&)> Extracted(
    const std::string& then_sql, bool matched = false,
    const std::string& extract = kExtract) {
  return [then_sql, matched, extract](const fs::path& d) {
    Obsfm(d, extract);
    if (matched) Obsfm(d, kMatch);
    if (!then_sql.empty()) Sql(d, then_sql);
  };
}
std::vector<std::pair<std::string, std::string>> WithPairs(
    std::vector<std::pair<std::string, std::string>> files) {
  files.push_back({"pl.txt", kThreePairs});
  return files;
}
void SetFirstKeypointX(const fs::path& d, int64_t image_id, float x) {
  obsfm::Database db = obsfm::Database::Open((d / "db.db").string());
  obsfm::FeatureKeypoints keypoints = db.ReadKeypoints(image_id);
  keypoints.at(0).x = x;
  db.WriteKeypoints(image_id, keypoints);
}
// Five images (the fewest of these that give a model) and their ten pairs.
std::vector<std::pair<std::string, std::string>> FiveImages(
    const std::string& extra_name = "", const std::string& extra = "") {
  std::vector<std::pair<std::string, std::string>> files =
      Folder(extra_name, extra);
  std::string pairs;
  for (int a = 18; a <= 22; ++a) {
    if (a >= 21) {
      const std::string name = "DJI_00" + std::to_string(a) + ".JPG";
      files.push_back({"img/" + name, Original(name)});
    }
    for (int b = a + 1; b <= 22; ++b) {
      pairs += "DJI_00" + std::to_string(a) + ".JPG DJI_00" +
               std::to_string(b) + ".JPG\n";
    }
  }
  files.push_back({"pl.txt", pairs});
  return files;
}
const char* kImage19 =
    "(SELECT image_id FROM images WHERE name = "
    "'DJI_0019.JPG')";

std::vector<Row> PosRows() {
  const std::string rig = kRig;
  auto pos = [&](const std::string& name, const std::string& text,
                 const std::string& message) {
    return Row{name, {{"p.csv", text}, {"r.json", rig}}, kPairs, 2, message,
               "out"};
  };
  return {
      pos("pos short row", "image,x,y,z\na,0,0\n",
          "p.csv:2: expected 4 columns"),
      pos("pos long row", "image,x,y,z\na,0,0,100,5\n",
          "p.csv:2: expected 4 columns"),
      pos("pos text number", "image,x,y,z\na,0,zero,100\n",
          "p.csv:2: column \"y\""),
      pos("pos nan", "image,x,y,z\na,0,nan,100\n", "p.csv:2: column \"y\""),
      pos("pos inf", "image,x,y,z\na,0,inf,100\n", "p.csv:2: column \"y\""),
      pos("pos 1e400", "image,x,y,z\na,0,1e400,100\n", "p.csv:2: column \"y\""),
      pos("pos latitude", "image,lat,lon,alt\na,95,0,100\n",
          "p.csv:2: latitude 95 is out of range"),
      pos("pos longitude", "image,lat,lon,alt\na,45,200,100\n",
          "p.csv:2: longitude 200 is out of range"),
      pos("pos duplicate image", "image,x,y,z\na,0,0,100\na,1,1,100\n",
          "p.csv:3: duplicate image"),
      pos("pos unknown camera", "image,x,y,z,camera\na,0,0,100,Q\n",
          "p.csv:2: unknown rig camera"),
      pos("pos empty", "", "p.csv"),
      pos("pos header only", "image,x,y,z\n", "p.csv"),
      pos("pos no image column", "name,x,y,z\na,0,0,100\n", "p.csv:1:"),
      pos("pos yaw 1e308", "image,x,y,z,yaw,pitch,roll\na,0,0,100,1e308,0,0\n",
          "p.csv:2: yaw 1e+308 is out of range [-360, 360] deg"),
      pos("pos pitch 100", "image,x,y,z,yaw,pitch,roll\na,0,0,100,0,100,0\n",
          "p.csv:2: pitch 100 is out of range [-90, 90]"),
      pos("pos unterminated quote", "image,x,y,z\n\"a,0,0,100\n", "p.csv:2:"),
      pos("pos binary", std::string("\x00\x01\xff\xfe\x89PNG", 8), "p.csv"),
      pos("pos negative sigma", "image,x,y,z,sigma_xy\na,0,0,100,-1\n",
          "p.csv:2:"),
      pos("pos capture time nan", "image,x,y,z,time\na,0,0,100,nan\n",
          "p.csv:2: column \"time\": \"nan\" is not a finite number"),
      pos("pos 1 MB field",
          "image,x,y,z\n" + std::string(1 << 20, 'a') + ",0,0\n",
          "p.csv:2: expected 4 columns"),
      pos("pos name with a space", "image,x,y,z\nmy photo.jpg,0,0,100\n",
          "p.csv:2: \"my photo.jpg\": the image name has a space"),
      pos(
          "pos 100 000 unknown columns: one warning",
          [] {
            std::string header = "image,x,y,z";
            for (int i = 0; i < 100000; ++i) header += ",c" + std::to_string(i);
            return header + "\na,0,0\n";
          }(),
          "p.csv:2: expected 100004 columns"),
      Row{"ground above every camera",
          {{"p.csv", kPos}, {"r.json", rig}},
          kPairs + " --ground-elevation 5000",
          2,
          "no overlapping pair among 3 images (3 without a ground footprint",
          "out"},
  };
}

std::vector<Row> RigRows() {
  auto rig = [](const std::string& name, const std::string& text,
                const std::string& message) {
    return Row{name, {{"p.csv", kPos}, {"r.json", text}}, kPairs, 2, message,
               "out"};
  };
  const std::string camera = R"("id": "N", "width": 600, "height": 400)";
  return {
      rig("rig invalid JSON", "{\n\"cameras\": [\n}", "r.json:3: invalid JSON"),
      rig("rig not an object", "[1, 2]", "must hold a JSON object"),
      rig("rig no cameras", "{}", "\"cameras\" must be a non-empty array"),
      rig("rig empty cameras", "{\"cameras\": []}",
          "\"cameras\" must be a non-empty array"),
      rig("rig negative focal",
          "{\"cameras\": [{" + camera + ", \"focal_px\": -5}]}", "r.json:1:"),
      rig("rig focal 1e400",
          "{\"cameras\": [{" + camera + ", \"focal_px\": 1e400}]}",
          "invalid JSON: number overflow"),
      rig("rig width 0",
          R"({"cameras": [{"id": "N", "width": 0, "height": 400, "focal_px": 5}]})",
          "r.json:1:"),
      rig("rig nested 100k levels",
          "{\"cameras\":\n" + std::string(100000, '[') +
              std::string(100000, ']') + "}",
          "r.json:2: JSON nested deeper than 64 levels"),
      rig("rig duplicate camera",
          "{\"cameras\": [{" + camera + ", \"focal_px\": 500}, {" + camera +
              ", \"focal_px\": 500}]}",
          "duplicate camera id"),
      rig("rig mount as text",
          "{\"cameras\": [{" + camera +
              ", \"focal_px\": 500, \"mount\": {\"pitch\": \"down\"}}]}",
          "r.json:1:"),
      rig("rig readout -5 ms",
          "{\"cameras\": [{" + camera +
              ", \"focal_px\": 500,\n \"readout_ms\": -5}]}",
          "r.json:2: \"readout_ms\" must lie in [0, 1000] ms"),
      rig("rig readout 5 s",
          "{\"cameras\": [{" + camera +
              ", \"focal_px\": 500, \"readout_ms\": 5000}]}",
          "r.json:1: \"readout_ms\" must lie in [0, 1000] ms"),
      rig("rig readout 1e400",
          "{\"cameras\": [{" + camera +
              ", \"focal_px\": 500,\n\n \"readout_ms\": 1e400}]}",
          "r.json:3: invalid JSON: number overflow"),
      Row{"rig missing", {{"p.csv", kPos}}, kPairs, 2, "r.json", "out"},
      Row{"rig is a folder",
          {{"p.csv", kPos}, {"r.json/x", ""}},
          kPairs,
          2,
          "r.json",
          "out"},
  };
}

std::vector<Row> ImageRows() {
  const std::string pairs = "pairs --images {d}/img --out {d}/out";
  const std::string extract = "extract --images {d}/img --database {d}/db.db";
  return {
      Row{"no images",
          {{"img/notes.txt", "x"}},
          pairs,
          2,
          "holds no images",
          "out"},
      Row{"no readable images",
          {{"img/a.jpg", "not a JPEG"}, {"img/b.png", ""}},
          pairs,
          2,
          "holds no readable images",
          "out"},
      Row{"pairs: decompression bomb skipped", Folder("bomb.jpg", Bomb()),
          pairs, 0, "bomb.jpg: declares 30000 x 30000 pixels", ""},
      Row{"pairs: truncated JPEG skipped",
          Folder("cut.jpg", Original("DJI_0021.JPG").substr(0, 30000)), pairs,
          0, "cut.jpg: truncated", ""},
      Row{"pairs: empty JPEG skipped", Folder("empty.jpg", ""), pairs, 0,
          "empty.jpg: is empty, not an image", ""},
      Row{"pairs: text as JPEG skipped", Folder("text.jpg", "hello\n"), pairs,
          0, "text.jpg: not a readable image", ""},
      Row{"pairs: GPS latitude 100.8 skipped", Folder("", ""), pairs, 0,
          "DJI_0020.JPG: EXIF GPS latitude 100.8 is out of range [-90, 90]", "",
          [](const fs::path& d) {
            auto image = Exiv2::ImageFactory::open(
                (d / "img" / "DJI_0020.JPG").string());
            image->readMetadata();
            image->exifData()["Exif.GPSInfo.GPSLatitude"] = "100/1 48/1 0/1";
            image->writeMetadata();
          }},
      Row{"pairs: name with a space skipped",
          Folder("my photo.jpg", Original("DJI_0021.JPG")), pairs, 0,
          "my photo.jpg: the image name has a space", ""},
      Row{"pairs: name starting with # skipped",
          Folder("#1.jpg", Original("DJI_0021.JPG")), pairs, 0,
          "#1.jpg: the image name starts with '#'", ""},
      Row{"pairs: a folder of links to the images",
          {},
          "pairs --images {d}/links/ --out {d}/out",
          0,
          "selected (mst-expansion): 2 pairs",
          "",
          [](const fs::path& d) {
            fs::create_directories(d / "links");
            for (const char* name :
                 {"DJI_0018.JPG", "DJI_0019.JPG", "DJI_0020.JPG"}) {
              fs::create_symlink(fs::absolute(kImages) / name,
                                 d / "links" / name);
            }
          }},
      Row{"pairs: limit", Folder("", ""), pairs + " --max-image-megapixels 0.1",
          2, "holds no readable images", "out"},
      Row{"extract: bomb and cut skipped",
          {{"img/ok.jpg", Original("DJI_0018.JPG")},
           {"img/bomb.jpg", Bomb()},
           {"img/cut.jpg", Original("DJI_0019.JPG").substr(0, 20000)}},
          extract + " --max-image-size 320",
          0,
          "bomb.jpg: declares 30000 x 30000",
          ""},
      Row{"extract: images missing", {}, extract, 2, "img", "db.db"},
      Row{"extract: rig size not the images'",
          {{"p.csv", kPosJpg},
           {"r.json", kRig},
           {"img/a.jpg", Jpeg(300, 200)},
           {"img/b.jpg", Jpeg(300, 200)},
           {"img/c.jpg", Jpeg(300, 200)}},
          extract + " --pos {d}/p.csv --rig {d}/r.json",
          2,
          "r.json: camera \"N\" is 600 x 400 px, but its image a.jpg is 300 x "
          "200 px",
          "db.db"},
      Row{"pairs: rig size not the images', before any pair",
          {{"p.csv", kPosJpg},
           {"r.json", kRig},
           {"img/a.jpg", Jpeg(300, 200)},
           {"img/b.jpg", Jpeg(300, 200)},
           {"img/c.jpg", Jpeg(300, 200)}},
          "pairs --pos {d}/p.csv --rig {d}/r.json --images {d}/img --out "
          "{d}/out",
          2,
          "r.json: camera \"N\" is 600 x 400 px, but its image a.jpg",
          "out"},
      Row{"extract: one image of another size skipped",
          {{"p.csv", kPosJpg},
           {"r.json", kRig},
           {"img/a.jpg", Jpeg(600, 400)},
           {"img/b.jpg", Jpeg(600, 400)},
           {"img/c.jpg", Jpeg(300, 200)}},
          extract + " --pos {d}/p.csv --rig {d}/r.json",
          0,
          "c.jpg: 300 x 200 px, not the 600 x 400 px of camera \"N\"; skipped",
          ""},
  };
}

std::vector<Row> CliRows() {
  const std::vector<std::pair<std::string, std::string>> good = {
      {"p.csv", kPos}, {"r.json", kRig}};
  return {
      Row{"unknown command",
          {},
          "frobnicate",
          2,
          "unknown command \"frobnicate\"; the commands: pairs",
          ""},
      Row{"no command", {}, "", 2, "A subcommand is required", ""},
      Row{"unknown flag", good, kPairs + " --bogus", 2, "--bogus", "out"},
      Row{"negative threads", good, kPairs + " --threads -1", 2,
          "--threads: must be a whole number >= 0 (not -1)", "out"},
      Row{"zero megapixels", good, kPairs + " --max-image-megapixels 0", 2,
          "--max-image-megapixels", "out"},
      Row{"unknown method", good, kPairs + " --method bogus", 2, "bogus",
          "out"},
      Row{"missing --out", good, "pairs --pos {d}/p.csv --rig {d}/r.json", 2,
          "--out", ""},
      Row{"verbosity 5", {}, "-v 5 devices", 2, "-v", ""},
      Row{"negative range factor", good, kPairs + " --max-range-factor -1", 2,
          "--max-range-factor", "out"},
      Row{"ground elevation nan", good, kPairs + " --ground-elevation nan", 2,
          "ground_elevation must be finite", "out"},
      Row{"--truth-rig without --truth", good,
          "run --images {d} --rig {d}/r.json --truth-rig {d}/r.json --out "
          "{d}/out",
          2, "--truth-rig requires --truth", "out"},
      Row{"demo --seed -1",
          {},
          "demo --seed -1 --out {d}/out",
          2,
          "--seed",
          "out"},
      Row{"map --refine-rig without --rig-constraints", WithDb(Folder("", "")),
          "map --images {d}/img --database {d}/db.db --out {d}/out "
          "--refine-rig",
          2, "--refine-rig requires --rig-constraints", "out"},
      Row{"map --rolling-shutter sideways", WithDb(Folder("", "")),
          "map --images {d}/img --database {d}/db.db --out {d}/out "
          "--rolling-shutter sideways",
          2, "--rolling-shutter", "out"},
      Row{"map --rig-constraints without a rig", WithDb(Folder("", "")),
          "map --images {d}/img --database {d}/db.db --out {d}/out "
          "--rig-constraints",
          2, "--rig-constraints requires --rig", "out"},
      Row{"extract --device with empty entries", Folder("", ""),
          "extract --images {d}/img --database {d}/db.db --device ,,,", 2,
          "--device: entry 1 of ',,,' is empty", "db.db"},
      Row{"extract --max-memory-mb -1", Folder("", ""),
          "extract --images {d}/img --database {d}/db.db --max-memory-mb -1", 2,
          "--max-memory-mb: must be a whole number >= 0 (not -1)", "db.db"},
      Row{"run --images a file", good, "run --images {d}/p.csv --out {d}/out",
          2, "p.csv: is not a folder", "out"},
  };
}

std::vector<Row> OutputRows() {
  std::vector<std::pair<std::string, std::string>> good = {{"p.csv", kPos},
                                                           {"r.json", kRig}};
  auto with = [&](std::pair<std::string, std::string> extra) {
    auto files = good;
    files.push_back(std::move(extra));
    return files;
  };
  return {
      Row{"pairs --out is a file", with({"out", "x"}), kPairs, 2,
          "exists and is not a folder", ""},
      Row{"pairs --out holds another tool's pairs.txt",
          with({"out/pairs.txt", "a b\n"}), kPairs, 2,
          "holds \"pairs.txt\" but no output of obsfm", "out/pairs.json"},
      Row{"map --out holds a COLMAP model",
          with({"out/sparse/0/cameras.txt", "# COLMAP\n"}),
          "map --database {d}/db.db --images {d} --out {d}/out", 2,
          "holds \"sparse\" but no output of obsfm", "out/summary.json",
          [](const fs::path& d) {
            obsfm::Database::Open((d / "db.db").string());
          }},
      Row{"run --out holds other files", with({"out/notes.txt", "mine"}),
          "run --images {d} --out {d}/out", 2, "is not an obsfm workspace",
          "out/obsfm_run.json"},
      Row{"run: a bad POS leaves no record to block the retry",
          {{"p.csv", "image,x,y,z\nDJI_0018.JPG,0,0\n"},
           {"r.json", kRig},
           {"img/DJI_0018.JPG", Original("DJI_0018.JPG")}},
          "run --images {d}/img --pos {d}/p.csv --rig {d}/r.json --out "
          "{d}/out",
          2,
          "p.csv:2: expected 4 columns",
          "out/obsfm_run.json"},
      Row{"run: a workspace inside its image folder resumes", FiveImages(),
          "run --images {d}/img --out {d}/img/ws", 0,
          "done before (skipped): pairs, extract, match, map", "",
          [](const fs::path& d) {
            Obsfm(d, "run --progress 0 --images {d}/img --out {d}/img/ws");
          }},
      Row{"run: --out the image folder itself", FiveImages(),
          "run --images {d}/img --out {d}/img/", 2,
          "img/: is the image folder: give the workspace its own",
          "img/obsfm_run.json"},
      Row{"run workspace record corrupt",
          with({"out/obsfm_run.json", "{\"inputs\": "}),
          "run --images {d} --out {d}/out", 2, "not a valid workspace record",
          "out/database.db"},
      Row{"run workspace record nested",
          with({"out/obsfm_run.json", "{\"a\":" + std::string(50000, '[')}),
          "run --images {d} --out {d}/out", 2, "JSON nested deeper than 64",
          "out/database.db"},
  };
}

std::vector<Row> DatabaseRows() {
  return {
      Row{"map: database not SQLite",
          {{"db.db", "not a database\n"}},
          "map --database {d}/db.db --images {d} --out {d}/out",
          2,
          "db.db",
          "out/summary.json"},
      Row{"match: database not SQLite",
          {{"db.db", std::string(4096, 'x')}, {"pl.txt", "a b\n"}},
          "match --database {d}/db.db --pairs {d}/pl.txt",
          2,
          "db.db",
          ""},
      Row{"extract: --database :memory: keeps nothing: refused", Folder("", ""),
          "extract --images {d}/img --database :memory:", 2,
          "error: :memory:: is no database file (SQLite would keep it in "
          "memory",
          ""},
      Row{"extract: a URI database in memory: refused", Folder("", ""),
          "extract --images {d}/img --database 'file:db?mode=memory'", 2,
          "file:db?mode=memory: is no database file", "db"},
      Row{"match: unknown image in pair list",
          {{"pl.txt", "a.jpg b.jpg\n"}},
          "match --database {d}/db.db --pairs {d}/pl.txt",
          2,
          "pl.txt:1: image \"a.jpg\" is not in the database",
          "",
          [](const fs::path& d) {
            obsfm::Database::Open((d / "db.db").string());
          }},
      Row{"match: a database of a newer COLMAP's schema: refused as it is",
          WithPairs(Folder("", "")), kMatch, 2,
          "is a database of neither COLMAP 3.8's schema nor 4.x's, which obsfm "
          "reads and writes: images has column(s) timestamp that no COLMAP "
          "schema obsfm knows has",
          "", Extracted("ALTER TABLE images ADD COLUMN timestamp INTEGER;")},
      Row{"extract: --database-schema 4 on a 3.8 database", Folder("", ""),
          kExtract + " --database-schema 4", 2,
          "db.db: is a COLMAP 3.8 database, not the 4 that --database-schema "
          "asks for",
          "", Extracted("")},
      Row{"match: descriptors that are not SIFT", WithPairs(Folder("", "")),
          kMatch, 2, "ALIKED_N16ROT descriptors, not SIFT", "",
          Extracted("UPDATE descriptors SET type = 1 WHERE image_id = 2;",
                    false, kExtract + " --database-schema 4")},
      Row{"match: one name on a line",
          {{"pl.txt", "a.jpg\n"}},
          "match --database {d}/db.db --pairs {d}/pl.txt",
          2,
          "pl.txt:1:",
          "",
          [](const fs::path& d) {
            obsfm::Database::Open((d / "db.db").string());
          }},
  };
}

std::vector<Row> FeatureRows() {
  const std::string no_keypoints =
      std::string("DELETE FROM keypoints WHERE image_id = ") + kImage19;
  const std::string no_descriptors =
      std::string("DELETE FROM descriptors WHERE image_id = ") + kImage19;
  const auto reextract = [](const fs::path& d) { Obsfm(d, kExtract); };
  const auto blob = [&](const std::string& name, const std::string& sql,
                        const std::string& message, const std::string& fix) {
    return Row{name,           WithPairs(Folder("", "")),
               kMatch,         2,
               message,        "",
               Extracted(sql), [fix](const fs::path& d) { Sql(d, fix); },
               "pairs: 3 ("};
  };
  return {
      Row{"match: pairs of an image not extracted yet wait, none stored",
          WithPairs(Folder("", "")), kMatch, 2,
          "db.db: 2 pairs wait for the features of 1 images not extracted yet "
          "(DJI_0019.JPG)",
          "", Extracted(no_keypoints + "; " + no_descriptors), reextract,
          "pairs: 3 (2 matched now, 1 already done)"},
      Row{"match: keypoints without descriptors wait",
          WithPairs(Folder("", "")), kMatch, 2,
          "2 pairs wait for the features of 1 images", "",
          Extracted(no_descriptors), reextract,
          "pairs: 3 (2 matched now, 1 already done)"},
      Row{"match: pairs of an image extraction skipped are left out",
          {{"p.csv", kPosJpg},
           {"r.json", kRig},
           {"img/a.jpg", Jpeg(600, 400)},
           {"img/b.jpg", Jpeg(600, 400)},
           {"img/c.jpg", Jpeg(300, 200)},
           {"pl.txt", "a.jpg b.jpg\na.jpg c.jpg\n"}},
          kMatch,
          0,
          "left out: 1 pairs of images skipped at extraction\n  c.jpg: 300 x "
          "200 px",
          "",
          [](const fs::path& d) {
            Obsfm(d,
                  "extract --images {d}/img --database {d}/db.db --pos "
                  "{d}/p.csv --rig {d}/r.json");
          }},
      blob("match: keypoints rows 2^31-1",
           "UPDATE keypoints SET rows = 2147483647 WHERE image_id = 1",
           "db.db: keypoints of image 1: rows=2147483647, cols=6 do not fit "
           "its blob of",
           "UPDATE keypoints SET rows = length(data) / 24"),
      blob("match: keypoints rows -5",
           "UPDATE keypoints SET rows = -5 WHERE image_id = 1",
           "db.db: keypoints of image 1: rows=-5, cols=6 do not fit",
           "UPDATE keypoints SET rows = length(data) / 24"),
      blob("match: keypoints of 3 columns",
           "UPDATE keypoints SET cols = 3 WHERE image_id = 2",
           "db.db: keypoints of image 2: 3 columns (COLMAP writes 2, 4 or 6)",
           "UPDATE keypoints SET cols = 6"),
      Row{"match: a NaN keypoint", WithPairs(Folder("", "")), kMatch, 2,
          "db.db: keypoints of image 3: keypoint 0 holds nan", "",
          [](const fs::path& d) {
            Obsfm(d, kExtract);
            SetFirstKeypointX(d, 3, std::nanf(""));
          },
          [](const fs::path& d) {
            Sql(d, "DELETE FROM keypoints WHERE image_id = 3");
            Obsfm(d, kExtract);
          },
          "pairs: 3 ("},
      blob("match: descriptors rows past their blob",
           "UPDATE descriptors SET rows = rows + 1 WHERE image_id = 2",
           "db.db: descriptors of image 2: rows=",
           "UPDATE descriptors SET rows = length(data) / 128"),
      blob("match: an image naming no camera",
           "UPDATE images SET camera_id = 99 WHERE image_id = 2",
           "db.db: image \"DJI_0019.JPG\" names camera 99, which the cameras "
           "table does not hold",
           "UPDATE images SET camera_id = 1"),
      blob("match: a camera of 0 x 0 px", "UPDATE cameras SET width = 0",
           "db.db: camera 1 is 0 x 360 px", "UPDATE cameras SET width = 640"),
      blob("match: a camera model obsfm cannot hold",
           "UPDATE cameras SET model = 5", "db.db: camera 1: camera model 5",
           "UPDATE cameras SET model = 2"),
      Row{"extract: other settings than the database's features",
          WithPairs(Folder("", "")), kExtract + " --max-features 100", 2,
          "db.db: its features were extracted with other settings "
          "(max_features 8192 -> 100): give a new database",
          "", Extracted("")},
      Row{"run: another --max-features redoes the extraction", FiveImages(),
          "run --images {d}/img --out {d}/ws --max-features 4000", 0,
          "warning: run: the features settings changed: redoing from extract",
          "",
          [](const fs::path& d) {
            Obsfm(d, "run --images {d}/img --out {d}/ws");
          }},
      Row{"map: a camera readout that does not parse", FiveImages(), kMap, 2,
          "db.db: obsfm_camera_readouts: camera 1 has readout \"-0.01 table\"",
          "out/summary.json",
          Extracted("UPDATE obsfm_camera_readouts SET readout = '-0.01 table'",
                    true, "extract --images {d}/img --database {d}/db.db")},
      Row{"map: two-view geometry rows past its blob", FiveImages(), kMap, 2,
          "db.db: two-view geometry of images 1 and 3: rows=", "",
          Extracted("UPDATE two_view_geometries SET rows = rows + 7 WHERE "
                    "pair_id = 2147483650",
                    true, "extract --images {d}/img --database {d}/db.db"),
          [](const fs::path& d) {
            Sql(d, "UPDATE two_view_geometries SET rows = length(data) / 8");
          },
          "images: "},
      Row{"map: a 0-byte database",
          {{"db.db", ""}},
          kMapNoImages,
          2,
          "db.db: is empty (0 bytes), not a database",
          "out/summary.json"},
      Row{"match: a 0-byte database is left as it is",
          {{"db.db", ""}, {"pl.txt", "a b\n"}},
          kMatch,
          2,
          "db.db: is empty (0 bytes)",
          ""},
      Row{"map: an SQLite file without COLMAP's tables",
          {},
          kMapNoImages,
          2,
          "db.db: is an SQLite file without COLMAP's tables",
          "",
          [](const fs::path& d) { Sql(d, "CREATE TABLE notes (a TEXT)"); }},
      Row{"map: a database without images",
          {},
          kMapNoImages,
          2,
          "db.db: holds no images",
          "out/summary.json",
          [](const fs::path& d) {
            obsfm::Database::Open((d / "db.db").string());
          }},
      Row{"run: blank images give no model: exit 3 with the reason",
          {{"img/a.jpg", Jpeg(600, 400)},
           {"img/b.jpg", Jpeg(600, 400)},
           {"img/c.jpg", Jpeg(600, 400)}},
          "run --images {d}/img --out {d}/out",
          3,
          "error: no model: ",
          ""},
      Row{"run: images without GPS: said once, every pair matched",
          WithoutGps(), "run --progress 0 --images {d}/img --out {d}/out", 0,
          "warning: {d}/img: 5 of 5 images have no GPS position (first: "
          "DJI_0018.JPG) and no POS file was given: no priors, every pair is "
          "matched",
          ""},
      Row{"run: copies of one image give no model: no baseline, exit 3",
          {{"img/a.jpg", Original("DJI_0018.JPG")},
           {"img/b.jpg", Original("DJI_0018.JPG")},
           {"img/c.jpg", Original("DJI_0018.JPG")},
           {"img/d.jpg", Original("DJI_0018.JPG")}},
          "run --images {d}/img --out {d}/out",
          3,
          "(4 of 4 images: no baseline: its verified pairs show the scene "
          "from one place (median shift 0.0 px",
          ""},
      Row{"run: a name that is not UTF-8 is skipped by name",
          FiveImages("bad\xff.JPG", Original("DJI_0023.JPG")),
          "run --images {d}/img --out {d}/out", 0,
          "img/bad\\xff.JPG: the image name is not UTF-8", ""},
  };
}

// A rendered block's run, and its GCP file as g.txt with `edit` applied to
// each observation line's fields (x y z px py image gcp role).
std::function<void(const fs::path&)> DemoWithGcps(
    const std::function<void(std::vector<std::string>&)>& edit) {
  return [edit](const fs::path& d) {
    Obsfm(d,
          "demo --strips 2 --exposures 2 --width 320 --height 240 "
          "--progress 0 --out {d}/demo");
    const obsfm::TextFile gcps =
        obsfm::TextFile::Read((d / "demo/block/gcp_list.txt").string());
    std::string text = gcps.lines.at(0) + "\n";
    for (size_t i = 1; i < gcps.lines.size(); ++i) {
      std::vector<std::string> fields;
      std::istringstream in(gcps.lines[i]);
      for (std::string f; in >> f;) fields.push_back(f);
      if (fields.size() >= 7) edit(fields);
      for (const std::string& f : fields) text += f + " ";
      text += "\n";
    }
    std::ofstream(d / "g.txt") << text;
  };
}

std::vector<Row> GcpRows() {
  const std::string map =
      "map --database {d}/demo/workspace/database.db --images "
      "{d}/demo/block/images --pos {d}/demo/block/pos.csv --rig "
      "{d}/demo/block/rig.json --gcp {d}/g.txt --out {d}/out";
  const auto restore = [](const fs::path& d) {
    fs::copy_file(d / "demo/block/gcp_list.txt", d / "g.txt",
                  fs::copy_options::overwrite_existing);
  };
  // Every GCP at the first one's position.
  auto first = std::make_shared<std::vector<std::string>>();
  return {
      Row{"map: GCPs given one position are refused",
          {},
          map,
          2,
          "is given the position of GCP 'gcp01' (line 2): two points cannot "
          "lie in one place",
          "out/summary.json",
          DemoWithGcps([first](std::vector<std::string>& f) {
            if (first->empty()) *first = f;
            std::copy(first->begin(), first->begin() + 3, f.begin());
          }),
          restore,
          "GCP: "},
      Row{"map: a GCP 1000 km up is refused",
          {},
          map,
          2,
          "g.txt:2: 114.357 30.5277 1e+06 in WGS84 has a height of 1e+06 m: no "
          "ground lies there",
          "out/summary.json",
          DemoWithGcps([](std::vector<std::string>& f) {
            if (f[6] == "gcp01") f[2] = "1000000";
          }),
          restore,
          "GCP: "},
  };
}

std::vector<Row> DemoRows() {
  const std::string small =
      "demo --strips 2 --exposures 2 --progress 0 "
      "--out {d}/demo";
  return {Row{"demo: another image size than the block rendered before",
              {},
              small + " --width 400 --height 300",
              2,
              "demo/block: holds a block rendered before with other settings "
              "(width 320 -> 400, height 240 -> 300)",
              "",
              [small](const fs::path& d) {
                Obsfm(d, small + " --width 320 --height 240");
              }},
          Row{"demo: another --seed than the block rendered before",
              {},
              small + " --width 320 --height 240 --seed 6",
              2,
              "demo/block: holds a block rendered before with other settings "
              "(seed 5 -> 6): give another --out, or remove the folder",
              "",
              [small](const fs::path& d) {
                Obsfm(d, small + " --width 320 --height 240");
              }}};
}

std::vector<Row> AllRows() {
  std::vector<Row> rows;
  for (auto part : {PosRows(), RigRows(), ImageRows(), CliRows(), OutputRows(),
                    DatabaseRows(), FeatureRows(), GcpRows(), DemoRows()}) {
    for (Row& row : part) rows.push_back(std::move(row));
  }
  return rows;
}

std::string Expand(std::string args, const std::string& dir) {
  for (size_t at; (at = args.find("{d}")) != std::string::npos;) {
    args.replace(at, 3, dir);
  }
  return args;
}

std::map<std::string, uint64_t> Fingerprints(
    const fs::path& dir, const std::vector<std::string>& paths) {
  std::map<std::string, uint64_t> out;
  for (const std::string& p : paths) {
    if (fs::is_regular_file(dir / p)) {
      out[p] = obsfm::Fnv1a64(obsfm::ReadFileBytes((dir / p).string()));
    }
  }
  return out;
}

TEST(BadInputs, EveryRowIsAnsweredAndNothingIsDamaged) {
  obsfm::ScopedTestDir dir;
  const std::vector<Row> rows = AllRows();
  EXPECT_GE(rows.size(), 60u);
  int index = 0;
  for (const Row& row : rows) {
    const fs::path d = dir.path() / ("row" + std::to_string(index++));
    fs::create_directories(d);
    std::vector<std::string> inputs;
    for (const auto& [path, bytes] : row.files) {
      fs::create_directories((d / path).parent_path());
      std::ofstream(d / path, std::ios::binary) << bytes;
      inputs.push_back(path);
    }
    if (row.prepare) row.prepare(d);
    const auto before = Fingerprints(d, inputs);
    const obsfm::CommandResult r = obsfm::RunCommand(
        std::string(OBSFM_BINARY) + " -v 1 " + Expand(row.args, d.string()));
    EXPECT_EQ(r.code, row.code) << row.name << "\n" << r.out;
    const std::string message = Expand(row.message, d.string());
    EXPECT_NE(r.out.find(message), std::string::npos)
        << row.name << ": expected \"" << message << "\" in\n"
        << obsfm::EchoText(r.out, 2000);
    // Each warning once: not in the log as the stage runs and again with
    // the summary.
    std::set<std::string> warnings;
    std::istringstream lines(r.out);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("warning: ", 0) != 0) continue;
      line.erase(0, 9);
      for (const char* stage : {"run: ", "map: "}) {
        if (line.rfind(stage, 0) == 0) line.erase(0, 5);
      }
      EXPECT_TRUE(warnings.insert(line).second)
          << row.name << ": warned twice: " << line << "\n"
          << r.out;
    }
    if (row.code != 0) {
      // The error is the last line, the only one, and short whatever the
      // input held (warnings may come before it).
      const size_t last = r.out.rfind('\n', r.out.size() - 2);
      const std::string error =
          r.out.substr(last == std::string::npos ? 0 : last + 1);
      EXPECT_EQ(error.rfind("error: ", 0), 0u) << row.name << "\n" << r.out;
      EXPECT_NE(error.find(message), std::string::npos) << row.name;
      EXPECT_LT(error.size(), 600u) << row.name;
      // Repeated warnings come as one (a header of 100 000 unknown columns).
      if (row.code == 2) {
        EXPECT_LE(std::count(r.out.begin(), r.out.end(), '\n'), 10) << row.name;
      }
      EXPECT_EQ(r.out.find("error: "), r.out.size() - error.size())
          << row.name << ": more than one error\n"
          << r.out;
    }
    if (!row.absent.empty()) {
      EXPECT_FALSE(fs::exists(d / row.absent)) << row.name;
    }
    EXPECT_EQ(Fingerprints(d, inputs), before) << row.name << ": input changed";
    if (row.fix) {
      row.fix(d);
      const obsfm::CommandResult rerun = obsfm::RunCommand(
          std::string(OBSFM_BINARY) + " -v 1 " + Expand(row.args, d.string()));
      EXPECT_EQ(rerun.code, 0) << row.name << ", fixed\n" << rerun.out;
      EXPECT_NE(rerun.out.find(row.rerun_message), std::string::npos)
          << row.name << ", fixed: expected \"" << row.rerun_message
          << "\" in\n"
          << obsfm::EchoText(rerun.out, 2000);
    }
  }
}

// `map --out` a run's workspace while the run holds it (flock(1) holds the
// run's lock here): refused before anything is written, then, once the
// lock is free, the same command maps.
TEST(BadInputs, MapIntoAWorkspaceARunHoldsIsRefused) {
  obsfm::ScopedTestDir dir;
  const fs::path d = dir.path();
  for (const auto& [path, bytes] : FiveImages()) {
    fs::create_directories((d / path).parent_path());
    std::ofstream(d / path, std::ios::binary) << bytes;
  }
  Obsfm(d, "run --progress 0 --images {d}/img --out {d}/ws");
  const fs::path summary = d / "ws" / "summary.json";
  const std::string before = obsfm::ReadFileBytes(summary.string());
  const std::string map =
      fmt::format("{} -v 0 map --images {} --database {} --out {}",
                  OBSFM_BINARY, (d / "img").string(),
                  (d / "ws" / "database.db").string(), (d / "ws").string());
  const obsfm::CommandResult held = obsfm::RunCommand(
      "flock " + (d / "ws" / ".obsfm_run.lock").string() + " " + map);
  EXPECT_EQ(held.code, 2) << held.out;
  EXPECT_NE(held.out.find("ws: is in use by another obsfm (process "),
            std::string::npos)
      << held.out;
  EXPECT_EQ(obsfm::ReadFileBytes(summary.string()), before);
  const obsfm::CommandResult free = obsfm::RunCommand(map);
  EXPECT_EQ(free.code, 0) << free.out;
  EXPECT_NE(free.out.find(" of 5 oriented"), std::string::npos) << free.out;
}

// `--pos <(...)`: a pipe can be read once, and a run reads its inputs more
// than once. Run again with new pipes of the same content, it resumes.
TEST(BadInputs, InputsGivenAsPipesAreReadOnce) {
  obsfm::ScopedTestDir dir;
  const fs::path d = dir.path();
  Obsfm(d,
        "demo --strips 2 --exposures 2 --width 320 --height 240 --progress 0 "
        "--out {d}/demo");
  const fs::path block = d / "demo" / "block";
  const std::string run = fmt::format(
      "bash -c '{} -v 0 run --progress 0 --images {} --pos <(cat {}) --rig "
      "<(cat {}) --out {}'",
      OBSFM_BINARY, (block / "images").string(), (block / "pos.csv").string(),
      (block / "rig.json").string(), (d / "ws").string());
  const obsfm::CommandResult first = obsfm::RunCommand(run);
  EXPECT_EQ(first.code, 0) << first.out;
  EXPECT_NE(first.out.find("of 20 oriented"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("georeferenced: "), std::string::npos) << first.out;
  const obsfm::CommandResult again = obsfm::RunCommand(run);
  EXPECT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("done before (skipped): pairs, extract, match, map"),
            std::string::npos)
      << again.out;
}

// A folder or file the user may not read is named with the system's
// reason, never taken for an empty folder or a missing file. Root may read
// anything, so as root the commands run as nobody (setpriv), from a copy
// of the binary that nobody may run.
TEST(BadInputs, WhatMayNotBeReadIsNamedWithTheReason) {
  obsfm::ScopedTestDir dir;
  fs::permissions(dir.path(), fs::perms::all);
  std::string binary = OBSFM_BINARY;
  std::string as_user;
  if (geteuid() == 0) {
    binary = (dir / "obsfm").string();
    fs::copy_file(OBSFM_BINARY, binary);
    as_user = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
  }
  const fs::path img = dir / "img";
  fs::create_directories(img / "sub");
  for (int i = 18; i <= 22; ++i) {
    const std::string name = "DJI_00" + std::to_string(i) + ".JPG";
    std::ofstream(img / name, std::ios::binary) << Original(name);
  }
  std::ofstream(dir / "p.csv") << "image,lat,lon,alt\n";
  const auto obsfm = [&](const std::string& args) {
    return obsfm::RunCommand(as_user + binary + " -v 0 run --images " +
                             img.string() + " --out " + (dir / "out").string() +
                             args);
  };
  const auto expect_error = [](const obsfm::CommandResult& r,
                               const std::string& message) {
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos)
        << "expected \"" << message << "\" in\n"
        << r.out;
  };
  fs::permissions(img / "sub", fs::perms::none);
  expect_error(obsfm(""), "error: " + (img / "sub").string() +
                              ": cannot be listed: Permission denied");
  fs::permissions(img, fs::perms::none);
  expect_error(obsfm(""), "error: --images: " + img.string() +
                              ": may not be read (Permission denied)");
  fs::permissions(img, fs::perms::all);
  fs::permissions(img / "sub", fs::perms::all);
  fs::permissions(dir / "p.csv", fs::perms::none);
  expect_error(obsfm(" --pos " + (dir / "p.csv").string()),
               "error: --pos: " + (dir / "p.csv").string() +
                   ": may not be read (Permission denied)");
  EXPECT_FALSE(fs::exists(dir / "out"));
  // Readable again: the run goes through.
  const obsfm::CommandResult fixed = obsfm("");
  EXPECT_EQ(fixed.code, 0) << fixed.out;
  EXPECT_NE(fixed.out.find(" of 5 oriented"), std::string::npos) << fixed.out;
}

}  // namespace
