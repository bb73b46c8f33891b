#pragma once

#include <map>
#include <string>

namespace obsfm {

// Maps each JSON pointer ("/cameras/1/focal_px") of a syntactically valid JSON
// text to the line where its value starts, so that a reader can report
// "FILE:LINE" for a value that parses but is wrong. The root is "".
std::map<std::string, int> JsonPointerLines(const std::string& text);

// Refuses a JSON text nested deeper than `max_depth` or larger than
// `max_bytes` before any parser sees it: parsers recurse or keep a frame per
// level, and 100k levels in 200 KB took gigabytes. Throws InputError naming
// `path` and the line where the limit is passed.
void CheckJsonLimits(const std::string& text, const std::string& path,
                     int max_depth = 64, size_t max_bytes = 16u << 20);

// Line of the pointer, or of its closest ancestor that is present.
int JsonLineOf(const std::map<std::string, int>& lines, std::string pointer);

}  // namespace obsfm
