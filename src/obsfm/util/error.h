#pragma once

#include <stdexcept>
#include <string>

namespace obsfm {

// A problem with user input that can be pinned to a file and (optionally) a
// line. The CLI prints what() after "error: " and exits with code 2.
class InputError : public std::runtime_error {
 public:
  // line <= 0 means "the whole file".
  InputError(std::string file, int line, const std::string& message);
  explicit InputError(const std::string& message);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  // The message without the "FILE:LINE: " prefix.
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string message_;
};

// A command that ran to its end without the result it exists for (no
// model: no pair of images could start one). What it computed and why it
// failed are written; the CLI prints what() after "error: " and exits with
// code 3.
class NoResultError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace obsfm
