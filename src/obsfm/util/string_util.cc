#include "obsfm/util/string_util.h"

#include <fmt/format.h>
#include <fnmatch.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

namespace obsfm {

std::string_view Trim(std::string_view s) {
  const char* kSpace = " \t\r\n\v\f";
  const size_t begin = s.find_first_not_of(kSpace);
  if (begin == std::string_view::npos) return {};
  const size_t end = s.find_last_not_of(kSpace);
  return s.substr(begin, end - begin + 1);
}

std::string ToLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(c));
  return out;
}

std::optional<double> ParseFiniteDouble(std::string_view s) {
  s = Trim(s);
  if (s.empty()) return std::nullopt;
  if (s.front() == '+') s.remove_prefix(1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

bool GlobMatch(const std::string& pattern, const std::string& name) {
  return fnmatch(pattern.c_str(), name.c_str(), 0) == 0;
}

std::vector<std::string> SplitLines(std::string_view text) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string line(text.substr(start, end - start));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    start = end + 1;
  }
  return lines;
}

std::optional<std::vector<std::string>> SplitCsvLine(std::string_view line) {
  std::vector<std::string> fields;
  std::string field;
  bool in_quotes = false;
  bool was_quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          field.push_back('"');
          ++i;
        } else {
          in_quotes = false;
        }
      } else {
        field.push_back(c);
      }
    } else if (c == '"' && std::string(Trim(field)).empty()) {
      field.clear();
      in_quotes = true;
      was_quoted = true;
    } else if (c == ',') {
      fields.emplace_back(was_quoted ? field : std::string(Trim(field)));
      field.clear();
      was_quoted = false;
    } else if (!(was_quoted && std::isspace(static_cast<unsigned char>(c)))) {
      field.push_back(c);
    }
  }
  if (in_quotes) return std::nullopt;
  fields.emplace_back(was_quoted ? field : std::string(Trim(field)));
  return fields;
}

uint64_t Fnv1a64(std::string_view bytes, uint64_t h) {
  for (const unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string Join(const std::vector<std::string>& parts,
                 std::string_view separator) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (i) out += separator;
    out += parts[i];
  }
  return out;
}

std::string JoinFirst(const std::vector<std::string>& parts, size_t count) {
  if (parts.size() <= count) return Join(parts, ", ");
  return Join(std::vector<std::string>(parts.begin(), parts.begin() + count),
              ", ") +
         ", ...";
}

std::string ShortNumber(double value) { return fmt::format("{:.6g}", value); }

std::string EchoText(std::string_view text, size_t max_chars) {
  std::string out;
  const size_t shown = std::min(text.size(), max_chars);
  // Text that is not UTF-8 shows its bytes past ASCII as escapes too.
  const bool utf8 = IsUtf8(text);
  for (size_t i = 0; i < shown; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c < 0x20 || c == 0x7F || (c >= 0x80 && !utf8)) {
      out += fmt::format("\\x{:02x}", c);
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  if (shown < text.size()) {
    out += fmt::format("... ({} characters)", text.size());
  }
  return out;
}

bool IsConfinedName(std::string_view name) {
  if (name.empty() || name.front() == '/') return false;
  for (const char c : name) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) return false;
  }
  size_t start = 0;
  while (start <= name.size()) {
    const size_t end = std::min(name.find('/', start), name.size());
    if (name.substr(start, end - start) == "..") return false;
    start = end + 1;
  }
  return true;
}

std::string SettingsDifference(const std::string& then,
                               const std::string& now) {
  std::istringstream a(then), b(now);
  std::vector<std::string> changes;
  for (std::string k1, v1, k2, v2; a >> k1 >> v1 && b >> k2 >> v2;) {
    if (k1 != k2 || v1 != v2) {
      changes.push_back(k1 == k2 ? k1 + " " + v1 + " -> " + v2
                                 : k1 + " " + v1 + " -> " + k2 + " " + v2);
    }
  }
  return Join(changes, ", ");
}

bool IsUtf8(std::string_view text) {
  size_t i = 0;
  while (i < text.size()) {
    const auto byte = [&](size_t k) {
      return static_cast<unsigned char>(text[k]);
    };
    const unsigned char c = byte(i);
    // Length and the smallest code point of a sequence of that length
    // (overlong forms are not UTF-8).
    int length = 1;
    uint32_t code = c, least = 0;
    if (c >= 0xF0 && c <= 0xF4) {
      length = 4, code = c & 0x07, least = 0x10000;
    } else if ((c & 0xF0) == 0xE0) {
      length = 3, code = c & 0x0F, least = 0x800;
    } else if ((c & 0xE0) == 0xC0) {
      length = 2, code = c & 0x1F, least = 0x80;
    } else if (c >= 0x80) {
      return false;
    }
    if (i + length > text.size()) return false;
    for (int k = 1; k < length; ++k) {
      if ((byte(i + k) & 0xC0) != 0x80) return false;
      code = (code << 6) | (byte(i + k) & 0x3F);
    }
    if (code < least || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF))
      return false;
    i += length;
  }
  return true;
}

std::string PairListNameProblem(std::string_view name) {
  if (name.empty()) return "an empty image name";
  if (!IsUtf8(name)) {
    return "the image name is not UTF-8 (summary.json, the report and "
           "COLMAP's text model hold names as UTF-8); rename the image";
  }
  if (name.front() == '#') {
    return "the image name starts with '#', which pair lists read as a "
           "comment; rename the image";
  }
  for (const char c : name) {
    if (c == ' ' || c == '\t') {
      return "the image name has a space, which pair lists (COLMAP's format: "
             "two names a line) cannot hold; rename the image";
    }
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) {
      return "the image name has a control character; rename the image";
    }
  }
  return "";
}

}  // namespace obsfm
