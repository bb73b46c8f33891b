#include "obsfm/pipeline/workspace.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <stdexcept>

#include "obsfm/util/error.h"
#include "obsfm/util/text_file.h"

namespace fs = std::filesystem;

namespace obsfm {

Workspace Workspace::Open(const fs::path& folder) {
  Workspace ws(folder);
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec)) {
    throw InputError(folder.string(), 0, "exists and is not a folder");
  }
  if (fs::exists(folder / kRecordName)) {
    try {
      ws.record_ =
          nlohmann::ordered_json::parse(ReadFileBytes(ws.record_path()));
    } catch (const std::exception& e) {
      throw InputError(
          ws.record_path(), 0,
          std::string("not a valid workspace record: ") + e.what());
    }
  } else if (fs::exists(folder, ec) && !fs::is_empty(folder, ec)) {
    throw InputError(folder.string(), 0,
                     fmt::format("exists, is not empty and is not an obsfm "
                                 "workspace (no {}); give a new or empty --out",
                                 kRecordName));
  }
  return ws;
}

std::string Workspace::Input(const std::string& key) const {
  const auto it = record_.find("inputs");
  if (it == record_.end() || !it->contains(key)) return "";
  return (*it)[key].get<std::string>();
}

void Workspace::SetInput(const std::string& key, const std::string& value) {
  record_["inputs"][key] = value;
  Save();
}

void Workspace::SetInputs(const std::map<std::string, std::string>& inputs) {
  for (const auto& [key, value] : inputs) record_["inputs"][key] = value;
  Save();
}

std::vector<std::string> Workspace::ChangedInputs(
    const std::map<std::string, std::string>& inputs) const {
  std::vector<std::string> changed;
  for (const auto& [key, value] : inputs) {
    if (Input(key) != value) changed.push_back(key);
  }
  return changed;
}

bool Workspace::Done(const std::string& stage) const {
  const auto it = record_.find("stages");
  if (it == record_.end()) return false;
  const auto st = it->find(stage);
  return st != it->end() && st->value("done", false);
}

double Workspace::TimeOf(const std::string& stage) const {
  const auto it = record_.find("stages");
  if (it == record_.end()) return 0;
  const auto st = it->find(stage);
  return st != it->end() ? st->value("time_s", 0.0) : 0.0;
}

void Workspace::SetDone(const std::string& stage, bool done, double time_s) {
  record_["stages"][stage] = {{"done", done}, {"time_s", time_s}};
  Save();
}

void Workspace::Remove(const fs::path& path, const std::string& why) const {
  std::error_code ec;
  if (!fs::exists(path, ec)) return;
  spdlog::warn("run: {}: removing {}", why, path.string());
  fs::remove_all(path, ec);
  if (ec) {
    throw std::runtime_error("cannot remove " + path.string() + ": " +
                             ec.message());
  }
}

void Workspace::Save() const {
  std::error_code ec;
  fs::create_directories(folder_, ec);
  if (ec) {
    throw InputError(folder_.string(), 0,
                     "cannot create folder: " + ec.message());
  }
  WriteFileAtomically(record_path(), record_.dump(2) + "\n");
}

}  // namespace obsfm
