#include "obsfm/util/text_file.h"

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

std::string ReadFileBytes(const std::string& path) {
  if (std::filesystem::is_directory(path)) {
    throw InputError(path, 0, "is a directory, expected a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path, 0,
                     std::string("cannot open: ") + std::strerror(errno));
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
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
  for (auto it = std::filesystem::recursive_directory_iterator(folder, ec);
       !ec && it != std::filesystem::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->is_regular_file()) {
      names.push_back(it->path().lexically_relative(folder).string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw std::runtime_error("cannot write " + tmp + ": " +
                               std::strerror(errno));
    }
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) throw std::runtime_error("write failed: " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace obsfm
