#include "obsfm/util/json_lines.h"

#include <fmt/format.h>

#include <cctype>
#include <vector>

#include "obsfm/util/error.h"

namespace obsfm {
namespace {

struct Frame {
  bool is_array = false;
  int index = -1;       // next element index of an array
  std::string key;      // pending key of an object
  std::string pointer;  // pointer of this container
};

}  // namespace

void CheckJsonLimits(const std::string& text, const std::string& path,
                     int max_depth, size_t max_bytes) {
  if (text.size() > max_bytes) {
    throw InputError(
        path, 0,
        fmt::format("is {:.1f} MB, more than the {:.0f} MB a "
                    "JSON input may have",
                    text.size() / 1048576.0, max_bytes / 1048576.0));
  }
  int depth = 0, line = 1;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) {
        throw InputError(
            path, line,
            fmt::format("JSON nested deeper than {} levels", max_depth));
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

std::map<std::string, int> JsonPointerLines(const std::string& text) {
  std::map<std::string, int> lines;
  std::vector<Frame> stack;
  int line = 1;
  bool expect_key = false;

  auto value_pointer = [&]() -> std::string {
    if (stack.empty()) return "";
    Frame& top = stack.back();
    if (top.is_array) return top.pointer + "/" + std::to_string(++top.index);
    return top.pointer + "/" + top.key;
  };

  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      continue;
    }
    if (std::isspace(static_cast<unsigned char>(c)) || c == ':') continue;
    if (c == ',') {
      expect_key = !stack.empty() && !stack.back().is_array;
      continue;
    }
    if (c == '}' || c == ']') {
      if (!stack.empty()) stack.pop_back();
      expect_key = false;
      continue;
    }
    if (c == '"') {
      std::string s;
      for (++i; i < text.size() && text[i] != '"'; ++i) {
        if (text[i] == '\\' && i + 1 < text.size()) ++i;
        if (text[i] == '\n') ++line;
        s.push_back(text[i]);
      }
      if (expect_key) {
        stack.back().key = s;
        expect_key = false;
      } else {
        lines.emplace(value_pointer(), line);
      }
      continue;
    }
    // Start of a value: object, array or scalar.
    const std::string pointer = value_pointer();
    lines.emplace(pointer, line);
    if (c == '{' || c == '[') {
      stack.push_back(Frame{c == '[', -1, "", pointer});
      expect_key = (c == '{');
    } else {
      while (i + 1 < text.size() && text[i + 1] != ',' && text[i + 1] != '}' &&
             text[i + 1] != ']' && text[i + 1] != '\n') {
        ++i;
      }
    }
  }
  return lines;
}

int JsonLineOf(const std::map<std::string, int>& lines, std::string pointer) {
  while (true) {
    auto it = lines.find(pointer);
    if (it != lines.end()) return it->second;
    if (pointer.empty()) return 0;
    pointer.erase(pointer.rfind('/'));
  }
}

}  // namespace obsfm
