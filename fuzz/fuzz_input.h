#pragma once

// Shared by the libFuzzer targets: the input as a file (the readers under
// test take paths, as the CLI does), and the rule that a parser may refuse
// input only with an InputError. Anything else escaping (another exception,
// a crash, a leak, a hang) is a finding.

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "obsfm/util/error.h"

namespace obsfm::fuzz {

// One file a process, rewritten for every input (in the system's temporary
// folder, removed at exit).
class InputFile {
 public:
  explicit InputFile(const std::string& extension)
      : path_(std::string(P_tmpdir) + "/obsfm_fuzz_" +
              std::to_string(getpid()) + extension) {}
  ~InputFile() { std::remove(path_.c_str()); }
  const std::string& Write(const uint8_t* data, size_t size) {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f) std::abort();
    if (size && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
    return path_;
  }

 private:
  std::string path_;
};

inline void Quiet() { spdlog::set_level(spdlog::level::off); }

// Runs the parser; an InputError is the expected answer to bad input.
template <typename Parse>
void ExpectOnlyInputErrors(Parse&& parse) {
  try {
    parse();
  } catch (const InputError&) {
  }
}

// One libFuzzer input as a file with this extension, given to
// parse(path) (one file per target and process).
template <typename Parse>
int ParseAsFile(const uint8_t* data, size_t size, const char* extension,
                Parse&& parse) {
  static InputFile file(extension);
  const std::string& path = file.Write(data, size);
  ExpectOnlyInputErrors([&] { parse(path); });
  return 0;
}

}  // namespace obsfm::fuzz
