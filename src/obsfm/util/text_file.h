#pragma once

#include <functional>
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

// A file descriptor for reading `path`, opened without waiting (a FIFO
// nothing writes to would block the open for ever) and in non-blocking
// mode; an InputError naming a folder or a file that cannot be opened.
int OpenInputFile(const std::string& path);

// The files under a folder, recursively (symbolic links to files count as
// files), as sorted names relative to it. Lexically relative: fs::relative
// resolves symbolic links, and a folder of links to the chosen images (the
// usual way to pick a subset) listed none of their names. A folder that
// cannot be listed is an InputError naming it.
std::vector<std::string> ListFilesUnder(const std::string& folder);

// Writes a file atomically: to PATH.tmp, then renamed over PATH, so that a
// crash never leaves a half-written output. Throws std::runtime_error with
// the reason (no space left on device), PATH.tmp removed.
void WriteFileAtomically(const std::string& path, const std::string& content);

// Writes a folder as a whole: `write` fills FOLDER.new, which then replaces
// FOLDER; when `write` throws (a full disk), FOLDER.new is removed and
// FOLDER is left as it was, so an output is the old one or the new one,
// never a mixture or a half.
void WriteFolderAtomically(
    const std::string& folder,
    const std::function<void(const std::string&)>& write);

// Creates a folder (and its parents) and checks that files can be written
// in it; throws InputError naming it with the reason.
void CreateWritableFolder(const std::string& folder);

}  // namespace obsfm
