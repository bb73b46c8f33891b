#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace obsfm {

std::string_view Trim(std::string_view s);
std::string ToLower(std::string_view s);

// Parses a whole field as a finite double ("1.5", "-2e3"); nullopt on empty
// fields, trailing garbage, NaN or infinity.
std::optional<double> ParseFiniteDouble(std::string_view s);

// 64-bit FNV-1a of bytes, continuing from `h` (chains several strings):
// file fingerprints and cache keys, not for security.
uint64_t Fnv1a64(std::string_view bytes, uint64_t h = 14695981039346656037ull);

// Shell-style glob match ('*', '?', '[...]') on a whole file name.
bool GlobMatch(const std::string& pattern, const std::string& name);

// The parts with `separator` between them ("a, b, c").
std::string Join(const std::vector<std::string>& parts,
                 std::string_view separator);

// Splits text into lines at '\n' (a trailing '\r' removed from each).
std::vector<std::string> SplitLines(std::string_view text);

// Splits one CSV line at commas. Double-quoted fields may hold commas and
// doubled quotes (""). Each field is trimmed. Returns nullopt on an
// unterminated quote.
std::optional<std::vector<std::string>> SplitCsvLine(std::string_view line);

}  // namespace obsfm
