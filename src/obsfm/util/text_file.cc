#include "obsfm/util/text_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"

namespace obsfm {

int OpenInputFile(const std::string& path) {
  if (std::filesystem::is_directory(path)) {
    throw InputError(path, 0, "is a directory, expected a file");
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    throw InputError(path, 0,
                     std::string("cannot open: ") + std::strerror(errno));
  }
  return fd;
}

std::string ReadFileBytes(const std::string& path) {
  // Once open, reads wait for a writer that is there (a shell's process
  // substitution) and end at once when there is none.
  const int fd = OpenInputFile(path);
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  std::string bytes;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      throw InputError(path, 0,
                       std::string("cannot read: ") + std::strerror(error));
    }
    if (n == 0) break;
    bytes.append(buffer, static_cast<size_t>(n));
  }
  ::close(fd);
  return bytes;
}

TextFile TextFile::Read(const std::string& path) {
  std::string content = ReadFileBytes(path);
  if (content.rfind("\xEF\xBB\xBF", 0) == 0) content.erase(0, 3);

  TextFile file;
  file.path = path;
  file.lines = SplitLines(content);
  return file;
}

std::vector<std::string> ListFilesUnder(const std::string& folder) {
  std::vector<std::string> names;
  std::error_code ec;
  std::filesystem::path at = folder;
  for (auto it = std::filesystem::recursive_directory_iterator(folder, ec);
       !ec && it != std::filesystem::recursive_directory_iterator();
       it.increment(ec)) {
    at = it->path();
    if (it->is_regular_file()) {
      names.push_back(it->path().lexically_relative(folder).string());
    }
  }
  // A folder that may not be listed is not an empty one.
  if (ec) throw InputError(at.string(), 0, "cannot be listed: " + ec.message());
  std::sort(names.begin(), names.end());
  return names;
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  const int fd =
      ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error("cannot write " + tmp + ": " +
                             std::strerror(errno));
  }
  // The reason of a failed write (a full disk says so), and no partial
  // file left behind it.
  auto fail = [&](int error) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " +
                             std::strerror(error));
  };
  for (size_t done = 0; done < content.size();) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : ENOSPC;
      ::close(fd);
      fail(error);
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0) fail(errno);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail(errno);
}

void CreateWritableFolder(const std::string& folder) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw InputError(folder, 0, "cannot create folder: " + ec.message());
  // A folder that exists may still refuse files (read-only, not ours):
  // found now, not after the work whose results it would hold.
  const std::string probe =
      (std::filesystem::path(folder) / ".obsfm_write_test").string();
  const int fd =
      ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError(
        folder, 0,
        std::string("cannot write in folder: ") + std::strerror(errno));
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

void WriteFolderAtomically(
    const std::string& folder,
    const std::function<void(const std::string&)>& write) {
  namespace fs = std::filesystem;
  const fs::path target(folder), fresh(folder + ".new"), old(folder + ".old");
  // Leftovers of a run killed here.
  fs::remove_all(fresh);
  fs::remove_all(old);
  fs::create_directories(fresh);
  try {
    write(fresh.string());
  } catch (...) {
    std::error_code ec;
    fs::remove_all(fresh, ec);
    throw;
  }
  if (fs::exists(target)) fs::rename(target, old);
  fs::rename(fresh, target);
  fs::remove_all(old);
}

}  // namespace obsfm
