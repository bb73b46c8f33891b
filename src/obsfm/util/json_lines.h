#pragma once

#include <map>
#include <string>

namespace obsfm {

// Maps each JSON pointer ("/cameras/1/focal_px") of a syntactically valid JSON
// text to the line where its value starts, so that a reader can report
// "FILE:LINE" for a value that parses but is wrong. The root is "".
std::map<std::string, int> JsonPointerLines(const std::string& text);

// Line of the pointer, or of its closest ancestor that is present.
int JsonLineOf(const std::map<std::string, int>& lines, std::string pointer);

}  // namespace obsfm
