#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace obsfm {

// JSON text for an output file (indent -1: one line). Bytes that are not
// UTF-8 (an image name from a foreign database) become U+FFFD: the outputs
// of finished work are written, never lost to an exception.
inline std::string JsonText(const nlohmann::json& json, int indent = 2) {
  return json.dump(indent, ' ', false,
                   nlohmann::json::error_handler_t::replace);
}

}  // namespace obsfm
