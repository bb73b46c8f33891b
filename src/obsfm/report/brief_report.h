#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace obsfm {

// The brief report `obsfm run` and `demo` print at the end, from a
// workspace's summary.json: images oriented, points, RMSE, pairs, GNSS and
// GCP residuals, ground truth error, then the time per stage, the stages
// done before, and where the report is.
std::string BriefReport(
    const nlohmann::ordered_json& summary,
    const std::vector<std::pair<std::string, double>>& timings_s,
    const std::vector<std::string>& skipped_stages,
    const std::string& report_path);

}  // namespace obsfm
