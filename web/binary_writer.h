// Little-endian binary messages for the page (web/README.md, "Server to page, binary").
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace kinema::web {

class BinaryWriter {
 public:
  explicit BinaryWriter(size_t reserve = 0) { bytes_.reserve(reserve); }
  void U32(uint32_t v) { Append(&v, sizeof v); }
  void F32(float v) { Append(&v, sizeof v); }
  // UTF-8 text zero-padded to a multiple of 4 bytes (its length is written by the caller).
  void PaddedText(std::string_view text) {
    bytes_.append(text.data(), text.size());
    bytes_.append((4 - text.size() % 4) % 4, '\0');
  }
  std::string Take() { return std::move(bytes_); }
  void Clear() { bytes_.clear(); }
  const std::string& bytes() const { return bytes_; }

 private:
  // The machines this runs on are little-endian (x86-64, aarch64): the bytes are the values'.
  void Append(const void* p, size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  std::string bytes_;
};

enum class BinaryKind : uint32_t { kRobotPose = 1, kMesh = 2, kSmplPose = 3 };

}  // namespace kinema::web
