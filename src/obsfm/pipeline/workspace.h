#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

namespace obsfm {

// An exclusive advisory lock (flock) on a file, held while the object
// lives; move-only. The kernel drops it when the process dies (kill -9
// included), so a stale lock file never blocks a later run.
class FileLock {
 public:
  FileLock() = default;
  // Locks `path` (created when missing) and writes this process's id into
  // it; when another process holds it, an InputError naming `what` and the
  // holder's process id.
  static FileLock Acquire(const std::filesystem::path& path,
                          const std::string& what);
  FileLock(FileLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  FileLock& operator=(FileLock&& other) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();

 private:
  int fd_ = -1;
};

// An `obsfm run` workspace folder (docs/interfaces.md) and its record,
// obsfm_run.json: the inputs it was made from (paths, file fingerprints,
// the pair method) and, per stage, whether it is done and how long it took.
// Every change of the record is saved at once, so an interrupted run
// resumes from what was finished.
class Workspace {
 public:
  static constexpr char kRecordName[] = "obsfm_run.json";

  static constexpr char kLockName[] = ".obsfm_run.lock";

  // The workspace at `folder`: created when missing or empty; an existing
  // one is loaded; locked (kLockName) while the object lives, so a second
  // run on it refuses, naming the process that holds it. A non-empty folder
  // without a record, a path that is a file, an unreadable record, or a
  // workspace in use is an InputError.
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
  FileLock lock_;
};

}  // namespace obsfm
