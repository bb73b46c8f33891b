#include "obsfm/report/run_report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "obsfm/io/colmap_model.h"
#include "obsfm/report/html_page.h"
#include "obsfm/testing/pinhole_images.h"
#include "obsfm/testing/test_dir.h"
#include "obsfm/util/text_file.h"

namespace obsfm {
namespace {

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// Two images of one camera (f 100, principal point (50, 50)) at x = 0 and
// 1, one point at (0, 0, 10): image a sees it exactly, image b 3 px right
// and 4 px down of where it projects (a 5 px error).
Reconstruction TwoImageModel() {
  Reconstruction rec = PinholeImagesAlongX(2, 1);
  rec.images[1].name = "a.jpg";
  rec.images[2].name = "b.jpg";
  rec.images[1].points2D = {{50, 50}};
  rec.images[2].points2D = {{50 - 10 + 3, 50 + 4}};
  rec.AddPoint({0, 0, 10}, {{1, 0}, {2, 0}});
  return rec;
}

class RunReport : public ::testing::Test {
 protected:
  void SetUp() override {
    ws_ = dir_ / "ws<&>";
    WriteText(ws_ / "summary.json", R"json({
      "images_total": 5, "images_oriented": 3, "points": 1234,
      "observations": 5678, "mean_track_length": 4.6,
      "reprojection_rmse_px": 0.5123, "pairs_verified": 26,
      "backend": "cpu<script>",
      "timings_s": {"extract": 12.5, "match": 3.25, "total": 20},
      "map_timings_s": {"tracks": 0.75},
      "gt": {"position_rmse_m": 0.0123, "position_max_m": 0.05,
             "rotation_rmse_deg": 0.0042},
      "unregistered": {"<img src=x onerror=alert(1)>.jpg":
                       "pose estimation failed (26 < 30 & more)"},
      "registration": {"rules": {"2D-3D": 2, "priors": 1}, "images": {
        "a.jpg": {"rule": "2D-3D", "inliers": 300, "correspondences": 310},
        "w<b>.jpg": {"rule": "priors", "inliers": 19, "correspondences": 24,
                     "center_error_m": 2.31, "center_sigmas": 0.43,
                     "rotation_error_deg": 1.5}}}
    })json");
    WriteText(ws_ / "pairs" / "pairs.json",
              R"({"method": "mst-expansion", "pairs": 27,
                  "intersection_tests": 300})");
  }

  std::string Report() {
    const std::string path = (dir_ / "report.html").string();
    WriteRunReport(ws_.string(), path);
    return ReadFileBytes(path);
  }

  ScopedTestDir dir_;
  std::filesystem::path ws_;
};

TEST_F(RunReport, TheSummaryTableHoldsWhatTheFilesSay) {
  const std::string html = Report();
  EXPECT_NE(html.find("<th>images oriented</th><td>3 of 5</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td>0.512 px</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>4.60</td>"), std::string::npos);
  EXPECT_NE(
      html.find("<td>mst-expansion (27 pairs; 300 intersection tests)</td>"),
      std::string::npos);
  EXPECT_NE(html.find("centres 0.012 m RMSE (max 0.050 m), rotations 0.0042 "
                      "deg RMSE"),
            std::string::npos);
  // Stage times: every stage but the total, the map's steps named so.
  EXPECT_NE(html.find("id=\"fig-times\""), std::string::npos);
  EXPECT_NE(html.find(">12.5 s<"), std::string::npos);
  EXPECT_NE(html.find(">map: tracks<"), std::string::npos);
  EXPECT_EQ(html.find(">total<"), std::string::npos);
  // No model in the workspace: no model figures.
  EXPECT_EQ(html.find("fig-residuals"), std::string::npos);
}

TEST_F(RunReport, WhatItEmbedsIsEscaped) {
  const std::string html = Report();
  EXPECT_EQ(html.find("<img src=x"), std::string::npos);
  EXPECT_EQ(html.find("cpu<script>"), std::string::npos);
  EXPECT_NE(html.find("<code>&lt;img src=x onerror=alert(1)&gt;.jpg</code>: "
                      "pose estimation failed (26 &lt; 30 &amp; more)"),
            std::string::npos);
  EXPECT_NE(html.find("cpu&lt;script&gt;"), std::string::npos);
  EXPECT_NE(html.find("ws&lt;&amp;&gt;</code>"), std::string::npos);
  // The page's own scripts are the only ones.
  const std::regex script("<script");
  EXPECT_EQ(
      std::distance(std::sregex_iterator(html.begin(), html.end(), script),
                    std::sregex_iterator()),
      1);
}

TEST_F(RunReport, EachImagesErrorIsItsMeanReprojectionError) {
  std::filesystem::create_directories(ws_ / "sparse");
  WriteColmapTextModel(TwoImageModel(), (ws_ / "sparse").string());
  const std::string html = Report();
  // Bars in name order: a.jpg 0 px, b.jpg 5 px.
  const size_t a = html.find(">a.jpg<"), b = html.find(">b.jpg<");
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  EXPECT_LT(a, b);
  EXPECT_NE(html.find(">0 px<", a), std::string::npos);
  EXPECT_NE(html.find(">5 px<", b), std::string::npos);
  EXPECT_NE(html.find("id=\"fig-topview\""), std::string::npos);
}

TEST(HtmlPage, EscapesTheFiveCharactersAndEncodesBase64) {
  EXPECT_EQ(HtmlEscape("<a href=\"x\">'&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;");
  // RFC 4648's test vectors.
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
}

// The images the priors' support accepted, each with its counts and how
// its pose agreed with them; the others (their own correspondences) not.
TEST_F(RunReport, NamesTheImagesThePriorsSupported) {
  const std::string html = Report();
  EXPECT_NE(html.find("Images oriented with the support of their priors"),
            std::string::npos);
  EXPECT_NE(html.find("<li><code>w&lt;b&gt;.jpg</code>: 19 of 24 "
                      "correspondences; centre 2.3 m (0.4 sigma) from its "
                      "GNSS prior, 1.5 deg from its attitude prior</li>"),
            std::string::npos)
      << html;
  EXPECT_EQ(html.find("<code>a.jpg</code>"), std::string::npos);
}

}  // namespace
}  // namespace obsfm
