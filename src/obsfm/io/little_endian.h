#pragma once

#include <string>

namespace obsfm {

// Appends `value`'s bytes to a binary model file's contents (COLMAP's are
// little-endian, as x86 and ARM hosts are).
template <typename T>
void PutLittleEndian(std::string* out, T value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace obsfm
