#pragma once

#include <string>
#include <vector>

namespace obsfm {

// A text file read whole, split into lines (CR LF or LF, a UTF-8 byte order
// mark removed), so that readers can report "FILE:LINE" for any problem.
struct TextFile {
  std::string path;
  std::vector<std::string> lines;  // lines[0] is line 1.

  // Throws InputError naming the path when the file cannot be read.
  static TextFile Read(const std::string& path);
};

// A whole file as bytes; throws InputError naming the path.
std::string ReadFileBytes(const std::string& path);

// The files under a folder, recursively (symbolic links to files count as
// files), as sorted names relative to it. Lexically relative: fs::relative
// resolves symbolic links, and a folder of links to the chosen images (the
// usual way to pick a subset) listed none of their names.
std::vector<std::string> ListFilesUnder(const std::string& folder);

// Writes a file atomically: to PATH.tmp, then renamed over PATH, so that a
// crash never leaves a half-written output. Throws std::runtime_error with
// the reason (no space left on device), PATH.tmp removed.
void WriteFileAtomically(const std::string& path, const std::string& content);

// Creates a folder (and its parents) and checks that files can be written
// in it; throws InputError naming it with the reason.
void CreateWritableFolder(const std::string& folder);

}  // namespace obsfm
