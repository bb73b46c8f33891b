#include "obsfm/report/eval_report.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "obsfm/report/html_page.h"
#include "obsfm/util/text_file.h"

using Json = nlohmann::ordered_json;

namespace obsfm {
namespace {

std::vector<std::pair<std::string, double>> Series(
    const Json& rows, const std::string& key, const std::string& sub = "") {
  std::vector<std::pair<std::string, double>> out;
  for (const Json& r : rows) {
    const Json* v = &r;
    if (!sub.empty()) {
      if (!r.contains(sub)) continue;
      v = &r[sub];
    }
    if (!v->contains(key)) continue;
    out.push_back({r.value("label", std::string()), (*v)[key].get<double>()});
  }
  return out;
}

std::string Table(const Json& rows) {
  std::string t =
      "<table><tr><th>method</th><th>pairs</th><th>verified</th><th>matching "
      "time</th><th>oriented</th><th>points</th><th>BA RMSE</th><th>centre "
      "error</th><th>rotation error</th><th>report</th></tr>";
  for (const Json& r : rows) {
    const std::string label = r.value("label", std::string());
    t += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.1f} s</td><td>{} / "
        "{}</td><td>{}</td><td>{:.3f} px</td><td>{}</td><td>{}</td><td><a "
        "href=\"runs/{}/report.html\">report</a></td></tr>",
        HtmlEscape(label), r.value("pairs", 0), r.value("pairs_verified", 0),
        r.value("match_time_s", 0.0), r.value("images_oriented", 0),
        r.value("images", 0), r.value("points", 0),
        r.value("reprojection_rmse_px", 0.0),
        r.contains("gt")
            ? fmt::format("{:.3f} m", r["gt"].value("position_rmse_m", 0.0))
            : "-",
        r.contains("gt")
            ? fmt::format("{:.4f} deg", r["gt"].value("rotation_rmse_deg", 0.0))
            : "-",
        HtmlEscape(label));
  }
  return t + "</table>\n";
}

}  // namespace

void WriteEvalReport(const std::string& eval_json, const std::string& path) {
  const Json j = Json::parse(ReadFileBytes(eval_json));
  std::string html = HtmlPageStart("obsfm evaluation of pair selection");
  html += fmt::format(
      "<p>{} images; {} intersection tests; {} distinct pairs matched once "
      "({:.1f} s); features {:.1f} s. A method's matching time is the sum of "
      "its pairs' times (one thread each). Pose errors are against the "
      "rendered block's ground truth after a similarity.</p>\n",
      j.value("images", 0), j.value("intersection_tests", 0),
      j.value("union_pairs", 0), j.value("match_union_time_s", 0.0),
      j.value("extract_time_s", 0.0));
  const Json& methods = j["methods"];
  if (!methods.empty()) {
    html += "<section><h2>Methods (Tables 2 and 3)</h2>" + Table(methods) +
            "</section>\n";
    html +=
        HtmlFigure("fig-pairs", "Pairs matched (Figure 16a)",
                   SvgBarChart(Series(methods, "pairs"), "pairs", "#4c78a8"),
                   "Image pairs each method selects.");
    html +=
        HtmlFigure("fig-match-time", "Matching time (Figure 16b)",
                   SvgBarChart(Series(methods, "match_time_s"), "s", "#f58518"),
                   "Descriptor matching and verification of the pairs.");
    html += HtmlFigure(
        "fig-oriented", "Images oriented (Table 2)",
        SvgBarChart(Series(methods, "images_oriented"), "images", "#54a24b"),
        "Images in the largest model.");
    const auto centre = Series(methods, "position_rmse_m", "gt");
    if (!centre.empty()) {
      html += HtmlFigure("fig-centre-error", "Camera centre error",
                         SvgBarChart(centre, "m", "#e45756"),
                         "RMSE of the camera centres against the truth.");
    }
  }
  for (const auto& [key, name, id] :
       {std::tuple<const char*, const char*, const char*>{
            "sweep_overlap_ratio", "Overlap ratio R_o (Figure 9)", "ro"},
        {"sweep_weight_ratio", "Weight ratio R_w (Figure 11)", "rw"}}) {
    if (!j.contains(key) || j[key].empty()) continue;
    const Json& rows = j[key];
    html +=
        fmt::format("<section><h2>{}</h2>{}</section>\n", name, Table(rows));
    html += HtmlFigure(
        fmt::format("fig-{}-oriented", id),
        std::string(name) + ": images connected",
        SvgBarChart(Series(rows, "images_oriented"), "images", "#54a24b"),
        "Images in the largest model, MST-Expansion pairs.");
    html += HtmlFigure(
        fmt::format("fig-{}-rmse", id), std::string(name) + ": BA RMSE",
        SvgBarChart(Series(rows, "reprojection_rmse_px"), "px", "#b279a2"),
        "Reprojection RMSE of the bundle adjustment.");
  }
  html += HtmlPageEnd();
  WriteFileAtomically(path, html);
}

}  // namespace obsfm
