#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace obsfm {

// Bytes of plain values, strings and vectors of plain values for the
// cluster's messages (sender and receiver are the same build: host byte
// order, no versioning).
class ByteWriter {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutString(const std::string& s) {
    Put<uint64_t>(s.size());
    bytes_ += s;
  }
  template <typename T>
  void PutVector(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    Put<uint64_t>(v.size());
    bytes_.append(reinterpret_cast<const char*>(v.data()),
                  v.size() * sizeof(T));
  }
  void PutBytes(const void* data, size_t size) {
    bytes_.append(static_cast<const char*>(data), size);
  }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

// Reads what a ByteWriter wrote; a message shorter than its contents is a
// std::runtime_error (never a read past its end).
class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    std::memcpy(&value, Advance(sizeof(T)), sizeof(T));
    return value;
  }
  std::string GetString() {
    const uint64_t n = Get<uint64_t>();
    return std::string(Advance(n), n);
  }
  template <typename T>
  std::vector<T> GetVector() {
    const uint64_t n = Get<uint64_t>();
    if (n > bytes_.size() / sizeof(T)) Fail();
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), Advance(n * sizeof(T)), n * sizeof(T));
    return v;
  }
  void GetBytes(void* data, size_t size) {
    if (size > 0) std::memcpy(data, Advance(size), size);
  }
  bool AtEnd() const { return offset_ == bytes_.size(); }

 private:
  const char* Advance(uint64_t n) {
    if (n > bytes_.size() - offset_) Fail();
    const char* p = bytes_.data() + offset_;
    offset_ += n;
    return p;
  }
  [[noreturn]] static void Fail() {
    throw std::runtime_error("cluster message: truncated");
  }
  const std::string& bytes_;
  size_t offset_ = 0;
};

}  // namespace obsfm
