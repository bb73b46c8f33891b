#include "obsfm/util/error.h"

namespace obsfm {
namespace {

std::string FormatLocation(const std::string& file, int line,
                           const std::string& message) {
  if (file.empty()) return message;
  if (line <= 0) return file + ": " + message;
  return file + ":" + std::to_string(line) + ": " + message;
}

}  // namespace

InputError::InputError(std::string file, int line, const std::string& message)
    : std::runtime_error(FormatLocation(file, line, message)),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

InputError::InputError(const std::string& message)
    : std::runtime_error(message), message_(message) {}

}  // namespace obsfm
