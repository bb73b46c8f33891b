#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

namespace obsfm {

// An `obsfm run` workspace folder (see the interfaces spec) and its record,
// obsfm_run.json: the inputs it was made from (paths, file fingerprints,
// the pair method) and, per stage, whether it is done and how long it took.
// Every change of the record is saved at once, so an interrupted run
// resumes from what was finished.
class Workspace {
 public:
  static constexpr char kRecordName[] = "obsfm_run.json";

  // The workspace at `folder`: created when missing or empty; an existing
  // one is loaded. A non-empty folder without a record, a path that is a
  // file, or an unreadable record is an InputError.
  static Workspace Open(const std::filesystem::path& folder);

  const std::filesystem::path& folder() const { return folder_; }
  std::filesystem::path database() const { return folder_ / "database.db"; }
  std::filesystem::path pairs_folder() const { return folder_ / "pairs"; }
  std::filesystem::path pairs_list() const {
    return pairs_folder() / "pairs.txt";
  }
  std::filesystem::path summary_json() const {
    return folder_ / "summary.json";
  }
  std::filesystem::path report_html() const { return folder_ / "report.html"; }
  std::string record_path() const { return (folder_ / kRecordName).string(); }

  // Whether the workspace was made before (its record has inputs).
  bool HasInputs() const { return record_.contains("inputs"); }
  std::string Input(const std::string& key) const;
  void SetInput(const std::string& key, const std::string& value);
  void SetInputs(const std::map<std::string, std::string>& inputs);
  // The keys of `inputs` whose recorded values differ.
  std::vector<std::string> ChangedInputs(
      const std::map<std::string, std::string>& inputs) const;

  bool Done(const std::string& stage) const;
  double TimeOf(const std::string& stage) const;
  void SetDone(const std::string& stage, bool done, double time_s = 0);

  // Removes a file or folder of the workspace when present, logging why.
  void Remove(const std::filesystem::path& path, const std::string& why) const;

 private:
  explicit Workspace(std::filesystem::path folder)
      : folder_(std::move(folder)) {}
  void Save() const;

  std::filesystem::path folder_;
  nlohmann::ordered_json record_ = nlohmann::ordered_json::object();
};

}  // namespace obsfm
