#pragma once

// Two runs' summary.json compared, what differs from run to run aside,
// and the stages a workspace records done.
#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "obsfm/util/text_file.h"

namespace obsfm {

// The summary without what differs from run to run: times (of the stages,
// the map steps, the global mapper's steps and the match stage's parts), how
// many of the repair's pairs a killed run had matched already, and how the work
// was spread over MPI ranks.
inline nlohmann::json Comparable(nlohmann::json summary) {
  for (const char* key :
       {"timings_s", "map_timings_s", "match_thread_s", "mapper", "cluster"}) {
    summary.erase(key);
  }
  if (summary.contains("repair")) {
    summary["repair"].erase("pairs_reused");
    summary["repair"].erase("time_s");
  }
  if (summary.contains("global_mapper")) {
    nlohmann::json& global = summary["global_mapper"];
    std::vector<std::string> times;
    for (const auto& [key, value] : global.items()) {
      if (key.size() > 2 && key.compare(key.size() - 2, 2, "_s") == 0)
        times.push_back(key);
    }
    for (const std::string& key : times) global.erase(key);
  }
  return summary;
}

// Where two summaries differ ("" when they agree): every key and value the
// same, real numbers bit for bit (the same inputs give the same model).
inline std::string Difference(const nlohmann::json& a, const nlohmann::json& b,
                              const std::string& at) {
  if (a.is_number_float() || b.is_number_float()) {
    if (!a.is_number() || !b.is_number()) return at + ": not both numbers";
    const double x = a.get<double>(), y = b.get<double>();
    return x == y ? "" : fmt::format("{}: {} against {}", at, x, y);
  }
  if (a.type() != b.type() || a.size() != b.size()) {
    return at + ": " + a.dump().substr(0, 200) + " against " +
           b.dump().substr(0, 200);
  }
  if (a.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (!b.contains(key)) return at + "/" + key + ": only in one";
      const std::string d = Difference(value, b[key], at + "/" + key);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a.is_array()) {
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string d = Difference(a[i], b[i], fmt::format("{}/{}", at, i));
      if (!d.empty()) return d;
    }
    return "";
  }
  return a == b ? "" : at + ": " + a.dump() + " against " + b.dump();
}

// The stages a workspace's record marks done (none while it is absent or
// being replaced).
inline std::set<std::string> DoneStages(
    const std::filesystem::path& workspace) {
  std::set<std::string> done;
  try {
    const nlohmann::json record = nlohmann::json::parse(
        ReadFileBytes((workspace / "obsfm_run.json").string()));
    for (const auto& [name, stage] : record.at("stages").items()) {
      if (stage.value("done", false)) done.insert(name);
    }
  } catch (const std::exception&) {
  }
  return done;
}

}  // namespace obsfm
