#include "obsfm/report/brief_report.h"

#include <fmt/format.h>

#include "obsfm/util/progress.h"
#include "obsfm/util/string_util.h"

namespace obsfm {

std::string BriefReport(
    const nlohmann::ordered_json& j,
    const std::vector<std::pair<std::string, double>>& timings_s,
    const std::vector<std::string>& skipped_stages,
    const std::string& report_path) {
  std::string r;
  r += fmt::format("images: {} of {} oriented", j.value("images_oriented", 0),
                   j.value("images_total", 0));
  if (j.contains("models") && j["models"].size() > 1) {
    r += fmt::format(" (largest of {} models)", j["models"].size());
  }
  r += "\n";
  r += fmt::format(
      "points: {}, observations {}, mean track length {:.2f}, reprojection "
      "RMSE {:.3f} px\n",
      j.value("points", 0), j.value("observations", 0),
      j.value("mean_track_length", 0.0), j.value("reprojection_rmse_px", 0.0));
  r += fmt::format(
      "pairs: {} selected ({}), {} verified\n", j.value("pairs_selected", 0),
      j.value("method", std::string("?")), j.value("pairs_verified", 0));
  if (j.contains("repair") && j["repair"].value("ran", false)) {
    const auto& repair = j["repair"];
    size_t verified = 0;
    for (const auto& p : repair["pairs"])
      verified += p.value("verified", false);
    r += fmt::format(
        "repair: {} weak images, {} pairs repaired ({} verified), {} still "
        "weak\n",
        repair.value("weak_images", 0), j.value("pairs_repaired", 0), verified,
        repair.value("still_weak", 0));
  }
  if (j.contains("gnss")) {
    r +=
        fmt::format("georeferenced: {} GNSS priors, similarity RMSE {:.2f} m\n",
                    j["gnss"].value("inliers", 0),
                    j["gnss"].value("similarity_rmse_m", 0.0));
  }
  for (const auto& camera :
       j.value("calibration", nlohmann::ordered_json::array())) {
    std::string prior;
    if (camera.contains("prior_focal_px") &&
        !camera["prior_focal_px"].is_null()) {
      prior = fmt::format(" (prior {:.1f} px, {:+.1f} %)",
                          camera["prior_focal_px"].get<double>(),
                          100 * camera["focal_change"].get<double>());
    }
    r +=
        fmt::format("camera {}: focal {:.1f} px{}, k1 {:.4f}, {}\n",
                    camera.value("camera_id", 0), camera.value("focal_px", 0.0),
                    prior, camera["radial"][0].get<double>(),
                    camera.value("self_calibration", std::string("?")));
  }
  if (j.contains("gcp")) {
    const auto& c = j["gcp"]["control_rmse_m"];
    const auto& k = j["gcp"]["check_rmse_m"];
    r += fmt::format(
        "GCP RMSE: control X {:.3f} Y {:.3f} Z {:.3f} m, check X {:.3f} Y "
        "{:.3f} Z {:.3f} m\n",
        c[0].get<double>(), c[1].get<double>(), c[2].get<double>(),
        k[0].get<double>(), k[1].get<double>(), k[2].get<double>());
  }
  if (j.contains("gt")) {
    r += fmt::format(
        "ground truth: camera centres {:.3f} m RMSE (max {:.3f} m), rotations "
        "{:.4f} deg RMSE, after a similarity\n",
        j["gt"].value("position_rmse_m", 0.0),
        j["gt"].value("position_max_m", 0.0),
        j["gt"].value("rotation_rmse_deg", 0.0));
  }
  std::vector<std::string> times;
  for (const auto& [stage, seconds] : timings_s) {
    times.push_back(stage + " " + FormatDuration(seconds));
  }
  r += "time: " + Join(times, ", ") + "\n";
  if (!skipped_stages.empty()) {
    r += "done before (skipped): " + Join(skipped_stages, ", ") + "\n";
  }
  if (!report_path.empty()) r += "report: " + report_path + "\n";
  return r;
}

}  // namespace obsfm
