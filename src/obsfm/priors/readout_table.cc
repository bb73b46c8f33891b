#include "obsfm/priors/readout_table.h"

#include <array>
#include <utility>

#include "obsfm/util/string_util.h"

namespace obsfm {
namespace {

// "make model" in lower case -> readout, milliseconds.
constexpr std::array<std::pair<const char*, double>, 13> kReadoutMs = {{
    {"dji phantom vision fc200", 74},  // Phantom 2 Vision
    {"dji fc300s", 33},                // Phantom 3 Advanced
    {"dji fc300c", 33},                // Phantom 3 Standard
    {"dji fc300x", 33},                // Phantom 3 Professional
    {"dji fc330", 33},                 // Phantom 4
    {"dji fc6310", 33},                // Phantom 4 Professional
    {"dji fc2103", 32},                // Mavic Air
    {"dji fc3170", 27},                // Mavic Air 2
    {"dji fc3411", 32},                // Air 2S
    {"dji fc220", 64},                 // Mavic Pro
    {"dji fc350", 30},                 // Inspire 1
    {"gopro hero4 black", 30},
    {"gopro hero8 black", 17},
}};

}  // namespace

std::optional<double> TableReadoutS(const std::string& make,
                                    const std::string& model) {
  const std::string key =
      ToLower(std::string(Trim(make)) + " " + std::string(Trim(model)));
  for (const auto& [name, ms] : kReadoutMs) {
    if (key == name) return ms / 1000;
  }
  return std::nullopt;
}

}  // namespace obsfm
