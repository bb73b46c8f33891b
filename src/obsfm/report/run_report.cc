#include "obsfm/report/run_report.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "obsfm/io/colmap_model.h"
#include "obsfm/report/html_page.h"
#include "obsfm/util/text_file.h"

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace obsfm {
namespace {

std::string ReadBytes(const fs::path& path) {
  return ReadFileBytes(path.string());
}

// Maps a data box onto a square-ish plot area, north up, equal scales.
struct PlotFrame {
  double min_x, min_y, scale, margin, height;
  PlotFrame(double x0, double y0, double x1, double y1, double width_px,
            double height_px, double margin_px)
      : min_x(x0), min_y(y0), margin(margin_px), height(height_px) {
    const double sx = (width_px - 2 * margin) / std::max(1e-9, x1 - x0);
    const double sy = (height_px - 2 * margin) / std::max(1e-9, y1 - y0);
    scale = std::min(sx, sy);
  }
  double X(double x) const { return margin + (x - min_x) * scale; }
  double Y(double y) const { return height - margin - (y - min_y) * scale; }
};

// Above this many images the per-image errors are shown as a histogram.
constexpr size_t kMaxImageBars = 150;

// Mean reprojection error of every oriented image.
std::vector<std::pair<std::string, double>> PerImageErrors(
    const Reconstruction& model) {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [id, image] : model.images) {
    if (!image.registered) continue;
    double sum = 0;
    size_t n = 0;
    for (size_t i = 0; i < image.point3D_ids.size(); ++i) {
      const int64_t p = image.point3D_ids[i];
      if (p < 0 || !model.points().count(p)) continue;
      const double e = model.ReprojectionError(model.point(p).xyz,
                                               {id, static_cast<uint32_t>(i)});
      if (std::isfinite(e)) {
        sum += e;
        ++n;
      }
    }
    out.push_back({image.name, n ? sum / n : 0.0});
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string TopView(const Reconstruction& model) {
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& [id, image] : model.images) {
    if (!image.registered) continue;
    lo = lo.cwiseMin(image.Center().head<2>());
    hi = hi.cwiseMax(image.Center().head<2>());
  }
  std::vector<const SfmPoint*> points;
  for (const auto& [id, p] : model.points()) points.push_back(&p);
  // Points within the robust extent (far outliers would shrink the plot).
  if (!points.empty()) {
    std::vector<double> xs, ys;
    for (const SfmPoint* p : points) {
      xs.push_back(p->xyz.x());
      ys.push_back(p->xyz.y());
    }
    auto quantile = [](std::vector<double> v, double q) {
      std::nth_element(v.begin(), v.begin() + size_t(q * (v.size() - 1)),
                       v.end());
      return v[size_t(q * (v.size() - 1))];
    };
    lo = lo.cwiseMin(Eigen::Vector2d(quantile(xs, 0.01), quantile(ys, 0.01)));
    hi = hi.cwiseMax(Eigen::Vector2d(quantile(xs, 0.99), quantile(ys, 0.99)));
  }
  if (lo.x() > hi.x()) return "";
  const double w = 900, h = 700;
  const PlotFrame f(lo.x(), lo.y(), hi.x(), hi.y(), w, h, 30);
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" "
      "viewBox=\"0 0 {} {}\"><rect width=\"100%\" height=\"100%\" "
      "fill=\"#f4f4f4\"/>",
      w, h, w, h);
  const size_t step = std::max<size_t>(1, points.size() / 20000);
  for (size_t i = 0; i < points.size(); i += step) {
    const SfmPoint& p = *points[i];
    if (p.xyz.x() < lo.x() || p.xyz.x() > hi.x() || p.xyz.y() < lo.y() ||
        p.xyz.y() > hi.y()) {
      continue;
    }
    svg += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"1.6\" height=\"1.6\" "
        "fill=\"rgb({},{},{})\"/>",
        f.X(p.xyz.x()), f.Y(p.xyz.y()), p.color[0], p.color[1], p.color[2]);
  }
  for (const auto& [id, image] : model.images) {
    if (!image.registered) continue;
    const Eigen::Vector3d c = image.Center();
    // Viewing direction, horizontal part, 8 % of the plot.
    const Eigen::Vector3d axis =
        image.cam_from_world.rotation.conjugate() * Eigen::Vector3d::UnitZ();
    const double len = 0.04 * std::max(hi.x() - lo.x(), hi.y() - lo.y());
    svg += fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" "
        "stroke=\"#d62728\" stroke-width=\"1\"/><circle cx=\"{:.1f}\" "
        "cy=\"{:.1f}\" r=\"2.5\" fill=\"#d62728\"><title>{}</title></circle>",
        f.X(c.x()), f.Y(c.y()), f.X(c.x() + len * axis.x()),
        f.Y(c.y() + len * axis.y()), f.X(c.x()), f.Y(c.y()),
        HtmlEscape(image.name));
  }
  return svg + "</svg>";
}

std::string GcpMap(const Json& gcp, const Reconstruction* model) {
  std::vector<Json> points;
  for (const auto& p : gcp.value("points", Json::array())) {
    if (p.contains("position_enu_m")) points.push_back(p);
  }
  if (points.empty()) return "";
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  double largest = 0;
  for (const Json& p : points) {
    const Eigen::Vector2d xy(p["position_enu_m"][0].get<double>(),
                             p["position_enu_m"][1].get<double>());
    lo = lo.cwiseMin(xy);
    hi = hi.cwiseMax(xy);
    if (p.contains("residual_m")) {
      largest = std::max(largest, std::hypot(p["residual_m"][0].get<double>(),
                                             p["residual_m"][1].get<double>()));
    }
  }
  if (model) {
    for (const auto& [id, image] : model->images) {
      if (!image.registered) continue;
      lo = lo.cwiseMin(image.Center().head<2>());
      hi = hi.cwiseMax(image.Center().head<2>());
    }
  }
  const double w = 900, h = 650;
  const PlotFrame f(lo.x(), lo.y(), hi.x(), hi.y(), w, h, 60);
  // Arrows: the largest horizontal residual drawn 80 px long.
  const double arrow_scale = largest > 0 ? 80.0 / largest : 0;
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" "
      "viewBox=\"0 0 {} {}\"><rect width=\"100%\" height=\"100%\" "
      "fill=\"white\"/><defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" "
      "refX=\"9\" refY=\"5\" markerWidth=\"6\" markerHeight=\"6\" "
      "orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"#333\"/></marker>"
      "</defs>",
      w, h, w, h);
  if (model) {
    for (const auto& [id, image] : model->images) {
      if (!image.registered) continue;
      svg += fmt::format(
          "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"1.5\" fill=\"#bbb\"/>",
          f.X(image.Center().x()), f.Y(image.Center().y()));
    }
  }
  for (const Json& p : points) {
    const double x = f.X(p["position_enu_m"][0].get<double>());
    const double y = f.Y(p["position_enu_m"][1].get<double>());
    const bool check = p.value("role", std::string()) == "check";
    svg += fmt::format(
        "<{} fill=\"{}\"><title>{}</title></{}>",
        check ? fmt::format("circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"6\"", x, y)
              : fmt::format("rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"11\" "
                            "height=\"11\"",
                            x - 5.5, y - 5.5),
        check ? "#1f77b4" : "#ff7f0e",
        HtmlEscape(p.value("name", std::string())), check ? "circle" : "rect");
    std::string label = p.value("name", std::string());
    if (p.contains("residual_m")) {
      const double dx = p["residual_m"][0].get<double>();
      const double dy = p["residual_m"][1].get<double>();
      const double dz = p["residual_m"][2].get<double>();
      svg += fmt::format(
          "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" "
          "stroke=\"#333\" stroke-width=\"1.5\" marker-end=\"url(#arrow)\"/>",
          x, y, x + dx * arrow_scale, y - dy * arrow_scale);
      label += fmt::format(" ({:.3f}, {:.3f}, {:.3f}) m", dx, dy, dz);
    } else {
      label += " (not measured)";
    }
    svg += fmt::format(
        "<text x=\"{:.1f}\" y=\"{:.1f}\" font-family=\"sans-serif\" "
        "font-size=\"11\">{}</text>",
        x + 8, y - 8, HtmlEscape(label));
  }
  svg += fmt::format(
      "<rect x=\"10\" y=\"10\" width=\"11\" height=\"11\" fill=\"#ff7f0e\"/>"
      "<text x=\"26\" y=\"20\" font-family=\"sans-serif\" "
      "font-size=\"12\">control</text><circle cx=\"96\" cy=\"16\" r=\"6\" "
      "fill=\"#1f77b4\"/><text x=\"106\" y=\"20\" font-family=\"sans-serif\" "
      "font-size=\"12\">check; arrows: horizontal residual, longest = {:.3f} "
      "m</text>",
      largest);
  return svg + "</svg>";
}

// A JSON file of the workspace, or an empty object when it is not there.
Json ReadJsonIfThere(const fs::path& path) {
  return fs::exists(path) ? Json::parse(ReadBytes(path)) : Json::object();
}

// The workspace's model, if it has one that can be read.
std::optional<Reconstruction> ReadModelIfThere(const fs::path& ws) {
  if (!fs::exists(ws / "sparse" / "images.txt")) return std::nullopt;
  try {
    return ReadColmapTextModel((ws / "sparse").string());
  } catch (const std::exception& e) {
    spdlog::warn("report: cannot read the model: {}", e.what());
    return std::nullopt;
  }
}

std::string TableRow(const std::string& key, const std::string& value) {
  return fmt::format("<tr><th>{}</th><td>{}</td></tr>", HtmlEscape(key),
                     HtmlEscape(value));
}

// The rows from the summary's optional parts: the backends that produced
// the features, the ground truth, the GCP errors.
std::string OptionalSummaryRows(const Json& summary) {
  std::string rows;
  if (summary.contains("features_backend")) {
    std::string features;
    for (const auto& [backend, images] : summary["features_backend"].items()) {
      features += fmt::format("{}{} {} images", features.empty() ? "" : ", ",
                              backend, images.get<size_t>());
    }
    rows += TableRow("features from", features);
  }
  if (summary.contains("gt")) {
    const Json& g = summary["gt"];
    rows += TableRow("ground truth (after a similarity)",
                     fmt::format("centres {:.3f} m RMSE (max {:.3f} m), "
                                 "rotations {:.4f} deg RMSE",
                                 g.value("position_rmse_m", 0.0),
                                 g.value("position_max_m", 0.0),
                                 g.value("rotation_rmse_deg", 0.0)));
  }
  if (summary.contains("gcp")) {
    const Json& c = summary["gcp"]["control_rmse_m"];
    const Json& k = summary["gcp"]["check_rmse_m"];
    rows += TableRow(
        "GCP RMSE X/Y/Z",
        fmt::format("control {:.3f} / {:.3f} / {:.3f} m, check {:.3f} / "
                    "{:.3f} / {:.3f} m",
                    c[0].get<double>(), c[1].get<double>(), c[2].get<double>(),
                    k[0].get<double>(), k[1].get<double>(),
                    k[2].get<double>()));
  }
  return rows;
}

std::string SummarySection(const Json& summary, const Json& pairs) {
  std::string table = "<table>";
  table += TableRow("images oriented",
                    fmt::format("{} of {}", summary.value("images_oriented", 0),
                                summary.value("images_total", 0)));
  table += TableRow("points", std::to_string(summary.value("points", 0)));
  table += TableRow("observations",
                    std::to_string(summary.value("observations", 0)));
  table +=
      TableRow("mean track length",
               fmt::format("{:.2f}", summary.value("mean_track_length", 0.0)));
  table += TableRow(
      "reprojection RMSE",
      fmt::format("{:.3f} px", summary.value("reprojection_rmse_px", 0.0)));
  table += TableRow("pair selection",
                    fmt::format("{} ({} pairs; {} intersection tests)",
                                pairs.value("method", std::string("?")),
                                pairs.value("pairs", 0),
                                pairs.value("intersection_tests", 0)));
  table += TableRow("pairs verified",
                    std::to_string(summary.value("pairs_verified", 0)));
  table += TableRow("backend", summary.value("backend", std::string("cpu")));
  table += OptionalSummaryRows(summary) + "</table>\n";
  return "<section><h2>Summary</h2>" + table + "</section>\n";
}

// Seconds per pipeline stage, then the map stage's steps.
std::string StageTimesFigure(const Json& summary) {
  std::vector<std::pair<std::string, double>> times;
  for (const char* key : {"timings_s", "map_timings_s"}) {
    if (!summary.contains(key)) continue;
    for (const auto& [stage, seconds] : summary[key].items()) {
      if (stage == "total") continue;
      times.push_back(
          {std::string(key) == "map_timings_s" ? "map: " + stage : stage,
           seconds.get<double>()});
    }
  }
  if (times.empty()) return "";
  return HtmlFigure("fig-times", "Time per stage",
                    SvgBarChart(times, "s", "#4c78a8"),
                    "Seconds per pipeline stage, then the map stage's steps.");
}

// Footprints, match graph and weight matrix, as the pairs stage drew them.
std::string PairFigures(const fs::path& ws, const Json& pairs) {
  std::string html;
  const fs::path folder = ws / "pairs";
  if (fs::exists(folder / "footprints.svg")) {
    html += HtmlFigure("fig-footprints", "Footprints",
                       InlineSvgFile((folder / "footprints.svg").string()),
                       "Ground footprints of the prior poses, by rig camera.");
  }
  std::string method = pairs.value("method", std::string());
  std::replace(method.begin(), method.end(), '-', '_');
  if (method.empty()) return html;
  const fs::path graph = folder / ("graph_" + method + ".svg");
  if (fs::exists(graph)) {
    html +=
        HtmlFigure("fig-graph", "Match graph", InlineSvgFile(graph.string()),
                   "Selected pairs over the footprint centres, coloured by "
                   "edge weight.");
  }
  const fs::path weights = folder / ("weights_" + method + ".png");
  if (fs::exists(weights)) {
    html += HtmlFigure(
        "fig-matrix", "Adjacency and weight matrix",
        fmt::format(
            "<img alt=\"weight matrix\" src=\"data:image/png;base64,{}\">",
            Base64(ReadBytes(weights))),
        "Entry (i, j): weight of the pair of images i and j; white: not "
        "selected.");
  }
  return html;
}

// Each oriented image's mean reprojection error: bars, or a histogram of
// them for many images.
std::string ResidualsFigure(const Reconstruction& model) {
  const auto errors = PerImageErrors(model);
  if (errors.empty()) return "";
  if (errors.size() <= kMaxImageBars) {
    return HtmlFigure("fig-residuals", "Reprojection error per image",
                      SvgBarChart(errors, "px", "#54a24b"),
                      "Mean reprojection error of each oriented image.");
  }
  double top = 0;
  for (const auto& [name, e] : errors) top = std::max(top, e);
  constexpr int kBins = 20;
  const double width = std::max(top, 1e-6) / kBins;
  std::vector<std::pair<std::string, double>> bins(kBins);
  for (int b = 0; b < kBins; ++b) {
    bins[b].first =
        fmt::format("{:.3f} - {:.3f} px", b * width, (b + 1) * width);
  }
  for (const auto& [name, e] : errors) {
    bins[std::min(kBins - 1, static_cast<int>(e / width))].second += 1;
  }
  return HtmlFigure("fig-residuals", "Reprojection error per image",
                    SvgBarChart(bins, "images", "#54a24b"),
                    "Histogram of the mean reprojection error of the "
                    "oriented images.");
}

std::string ModelFigures(const Reconstruction& model) {
  std::string html = ResidualsFigure(model);
  const std::string top = TopView(model);
  if (!top.empty()) {
    html += HtmlFigure("fig-topview", "Points and cameras (top view)", top,
                       "Sparse points in their colours, camera centres with "
                       "their viewing directions (red); east right, north up.");
  }
  return html;
}

std::string UnregisteredSection(const Json& summary) {
  if (!summary.contains("unregistered") || summary["unregistered"].empty()) {
    return "";
  }
  std::string list = "<ul>";
  for (const auto& [name, why] : summary["unregistered"].items()) {
    list += fmt::format("<li><code>{}</code>: {}</li>", HtmlEscape(name),
                        HtmlEscape(why.get<std::string>()));
  }
  return "<section><h2>Images not oriented</h2>" + list + "</ul></section>\n";
}

// The images a registration rule other than their own correspondences
// accepted (the priors' support), with how their pose agreed with them.
std::string SupportedByPriorsSection(const Json& summary) {
  if (!summary.contains("registration")) return "";
  std::string list;
  for (const auto& [name, how] : summary["registration"]["images"].items()) {
    if (how.value("rule", "") != "priors") continue;
    std::string line = fmt::format(
        "<li><code>{}</code>: {} of {} correspondences; centre {:.1f} m "
        "({:.1f} sigma) from its GNSS prior",
        HtmlEscape(name), how.value("inliers", 0),
        how.value("correspondences", 0), how.value("center_error_m", 0.0),
        how.value("center_sigmas", 0.0));
    if (how.contains("rotation_error_deg")) {
      line += fmt::format(", {:.1f} deg from its attitude prior",
                          how["rotation_error_deg"].get<double>());
    }
    list += line + "</li>";
  }
  if (list.empty()) return "";
  return "<section><h2>Images oriented with the support of their "
         "priors</h2><p>Too few correspondences to orient them alone; their "
         "poses agree with their GNSS and attitude priors.</p><ul>" +
         list + "</ul></section>\n";
}

}  // namespace

void WriteRunReport(const std::string& workspace, const std::string& path) {
  const fs::path ws(workspace);
  const Json summary = ReadJsonIfThere(ws / "summary.json");
  const Json pairs = ReadJsonIfThere(ws / "pairs" / "pairs.json");
  const std::optional<Reconstruction> model = ReadModelIfThere(ws);

  std::string html = HtmlPageStart("obsfm report");
  html += fmt::format("<p>Workspace: <code>{}</code></p>\n",
                      HtmlEscape(fs::absolute(ws).string()));
  html += SummarySection(summary, pairs);
  html += StageTimesFigure(summary);
  html += PairFigures(ws, pairs);
  if (model) html += ModelFigures(*model);
  if (summary.contains("gcp")) {
    const std::string map = GcpMap(summary["gcp"], model ? &*model : nullptr);
    if (!map.empty()) {
      html += HtmlFigure("fig-gcp", "Ground control residuals", map,
                         "Control (squares) and check points (circles); arrows "
                         "show the horizontal residual (images minus survey).");
    }
  }
  html += SupportedByPriorsSection(summary);
  html += UnregisteredSection(summary);
  html += HtmlPageEnd();
  WriteFileAtomically(path, html);
}

}  // namespace obsfm
