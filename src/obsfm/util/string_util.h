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

// A number as a message shows it: at most 6 significant digits ("1e+308",
// not 309 digits).
std::string ShortNumber(double value);

// Text from an input as a message echoes it: control characters escaped
// (\n, \x1b: nothing reaches the terminal raw) and cut after `max_chars`
// with the length said ("abc... (200000000 characters)").
std::string EchoText(std::string_view text, size_t max_chars = 80);

// Whether an image name from an input (a database, a POS file) may be
// joined to the image folder: relative, no ".." component, no control
// character. A crafted database naming "../../etc/passwd" must not make a
// command read outside the folder.
bool IsConfinedName(std::string_view name);

// Why an image name cannot go into a pair list ("a.jpg b.jpg" a line, as
// COLMAP reads them; "#" starts a comment): whitespace, a leading '#' or a
// control character; empty when it can.
std::string PairListNameProblem(std::string_view name);

// The settings that differ between two lines of "key value" pairs (as
// ExtractionSettings writes them), as "key then -> now, ...".
std::string SettingsDifference(const std::string& then, const std::string& now);

// Whether `text` is well-formed UTF-8 (no overlong forms, surrogates or
// code points past U+10FFFF).
bool IsUtf8(std::string_view text);

// 64-bit FNV-1a of bytes, continuing from `h` (chains several strings):
// file fingerprints and cache keys, not for security.
uint64_t Fnv1a64(std::string_view bytes, uint64_t h = 14695981039346656037ull);

// Shell-style glob match ('*', '?', '[...]') on a whole file name.
bool GlobMatch(const std::string& pattern, const std::string& name);

// The parts with `separator` between them ("a, b, c").
std::string Join(const std::vector<std::string>& parts,
                 std::string_view separator);

// The first `count` parts joined by ", ", then ", ..." when there are
// more: names in a message that must stay one line.
std::string JoinFirst(const std::vector<std::string>& parts, size_t count);

// Splits text into lines at '\n' (a trailing '\r' removed from each).
std::vector<std::string> SplitLines(std::string_view text);

// Splits one CSV line at commas. Double-quoted fields may hold commas and
// doubled quotes (""). Each field is trimmed. Returns nullopt on an
// unterminated quote.
std::optional<std::vector<std::string>> SplitCsvLine(std::string_view line);

}  // namespace obsfm
