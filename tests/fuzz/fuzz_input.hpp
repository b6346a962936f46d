#pragma once
// Helpers shared by the fuzz targets: a reader that takes typed values off the fuzzer's bytes
// (zeros once they run out, so every input is usable), and the rule every target follows: a
// project error (core::Error and below: named, with the value) is the expected answer to bad
// input; anything else escaping (std::out_of_range, YAML::Exception, a crash) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "endoservo/can/frame.hpp"

namespace endoservo::fuzz {

class Input {
 public:
  Input(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  template <typename T>
  T take() {
    T v{};
    const size_t n = std::min(sizeof(T), size_ - pos_);
    if (n > 0) std::memcpy(&v, data_ + pos_, n);
    pos_ += n;
    return v;
  }
  bool takeBool() { return (take<uint8_t>() & 1u) != 0; }
  std::vector<uint8_t> takeBytes(size_t n) {
    n = std::min(n, size_ - pos_);
    std::vector<uint8_t> out(data_ + pos_, data_ + pos_ + n);
    pos_ += n;
    return out;
  }
  std::vector<uint8_t> rest() { return takeBytes(size_ - pos_); }
  /// A CAN frame: 2 bytes of identifier (11 bits), 1 of flags and length, up to 8 of data.
  can::Frame takeFrame() {
    can::Frame f;
    f.id = take<uint16_t>() & can::kMaxStandardId;
    const uint8_t flags = take<uint8_t>();
    f.dlc = flags & 0x0F;
    if (f.dlc > can::kMaxDataBytes) f.dlc = can::kMaxDataBytes;
    f.remote = (flags & 0x10) != 0;
    for (uint8_t i = 0; i < f.dlc; ++i) f.data[i] = take<uint8_t>();
    return f;
  }
  bool empty() const { return pos_ >= size_; }
  size_t remaining() const { return size_ - pos_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

/// Where the targets that need files write them: a tmpfs (/dev/shm) where there is one, since
/// a file per input on a disk file system costs more than the parsing under test.
inline std::filesystem::path scratchDir() {
  std::error_code ec;
  if (std::filesystem::is_directory("/dev/shm", ec)) return "/dev/shm";
  return std::filesystem::temp_directory_path();
}

inline std::string asText(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace endoservo::fuzz
