#include "obsfm/pipeline/workspace.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "obsfm/util/error.h"
#include "obsfm/util/json_lines.h"
#include "obsfm/util/json_text.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"

namespace fs = std::filesystem;

namespace obsfm {

FileLock FileLock::Acquire(const fs::path& path, const std::string& what) {
  FileLock lock;
  lock.fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock.fd_ < 0) {
    throw InputError(path.string(), 0,
                     std::string("cannot open: ") + std::strerror(errno));
  }
  if (::flock(lock.fd_, LOCK_EX | LOCK_NB) != 0) {
    char holder[32] = {0};
    const ssize_t n = ::pread(lock.fd_, holder, sizeof(holder) - 1, 0);
    const std::string pid =
        n > 0 ? std::string(Trim(std::string(holder, n))) : std::string("?");
    throw InputError(
        what, 0,
        fmt::format("is in use by another obsfm (process {}); wait for it to "
                    "finish or give another --out",
                    pid));
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(lock.fd_, 0) != 0 ||
      ::pwrite(lock.fd_, pid.data(), pid.size(), 0) !=
          static_cast<ssize_t>(pid.size())) {
    spdlog::warn("{}: cannot write the process id", path.string());
  }
  return lock;
}

FileLock& FileLock::operator=(FileLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

namespace {

// Empty, or holding only the lock of a run that stopped before writing.
bool EmptyButTheLock(const fs::path& folder) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.path().filename() != Workspace::kLockName) return false;
  }
  return true;
}

// The record as this class writes it: an object whose "inputs" hold
// strings and whose "stages" hold objects; anything else would surface as
// a JSON library exception at the first lookup.
void CheckRecordShape(const nlohmann::ordered_json& record,
                      const std::string& path) {
  const auto fail = [&](const std::string& what) {
    throw InputError(path, 0, "not a valid workspace record: " + what);
  };
  if (!record.is_object()) fail("not a JSON object");
  if (const auto it = record.find("inputs"); it != record.end()) {
    if (!it->is_object()) fail("\"inputs\" is not an object");
    for (const auto& [key, value] : it->items()) {
      if (!value.is_string())
        fail("input \"" + EchoText(key, 40) + "\" is not text");
    }
  }
  if (const auto it = record.find("stages"); it != record.end()) {
    if (!it->is_object()) fail("\"stages\" is not an object");
    for (const auto& [key, value] : it->items()) {
      if (!value.is_object())
        fail("stage \"" + EchoText(key, 40) + "\" is not an object");
    }
  }
}

}  // namespace

Workspace Workspace::Open(const fs::path& folder) {
  Workspace ws(folder);
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec)) {
    throw InputError(folder.string(), 0, "exists and is not a folder");
  }
  if (fs::is_directory(folder, ec) && !fs::exists(folder / kRecordName) &&
      !EmptyButTheLock(folder)) {
    throw InputError(folder.string(), 0,
                     fmt::format("exists, is not empty and is not an obsfm "
                                 "workspace (no {}); give a new or empty --out",
                                 kRecordName));
  }
  CreateWritableFolder(folder.string());
  ws.lock_ = FileLock::Acquire(folder / kLockName, folder.string());
  if (fs::exists(folder / kRecordName)) {
    try {
      const std::string text = ReadFileBytes(ws.record_path());
      CheckJsonLimits(text, ws.record_path());
      ws.record_ = nlohmann::ordered_json::parse(text);
      CheckRecordShape(ws.record_, ws.record_path());
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw InputError(
          ws.record_path(), 0,
          std::string("not a valid workspace record: ") + e.what());
    }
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
  WriteFileAtomically(record_path(), JsonText(record_) + "\n");
}

}  // namespace obsfm
