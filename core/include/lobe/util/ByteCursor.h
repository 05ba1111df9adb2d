#pragma once
// Bounds-checked little-endian reading from a byte range (a mapped file or a
// fuzzer's buffer). Every read names its field; a short or bad read throws
// lobe::InputError("<name>: <problem> at byte N"), never reads past the end.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#include "lobe/util/Error.h"

namespace lobe {

class ByteCursor {
 public:
  ByteCursor(std::span<const std::uint8_t> bytes, std::string name)
      : bytes_(bytes), name_(std::move(name)) {}

  const std::string& name() const { return name_; }
  std::uint64_t position() const { return pos_; }
  std::uint64_t size() const { return bytes_.size(); }
  std::uint64_t remaining() const { return bytes_.size() - pos_; }
  bool atEnd() const { return pos_ == bytes_.size(); }
  void seek(std::uint64_t pos) {
    if (pos > bytes_.size()) fail("seek past the end", pos);
    pos_ = pos;
  }

  [[noreturn]] void fail(const std::string& problem) const { fail(problem, pos_); }
  [[noreturn]] void fail(const std::string& problem, std::uint64_t at) const {
    throw InputError(name_ + ": " + problem + " at byte " + std::to_string(at));
  }

  // Fails, naming the field, unless n more bytes are present.
  void need(std::uint64_t n, const std::string& what) const {
    if (remaining() < n)
      throw InputError(name_ + ": truncated at byte " + std::to_string(size()) + " (" + what +
                       " needs " + std::to_string(n) + " bytes from byte " + std::to_string(pos_) +
                       ")");
  }

  // The next n bytes, advancing past them.
  const std::uint8_t* take(std::uint64_t n, const std::string& what) {
    need(n, what);
    const std::uint8_t* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }

  std::uint8_t u8(const std::string& what) { return *take(1, what); }
  std::uint16_t u16(const std::string& what) { return load16(take(2, what)); }
  std::uint32_t u32(const std::string& what) { return load32(take(4, what)); }
  std::int32_t i32(const std::string& what) { return std::int32_t(u32(what)); }
  std::uint64_t u64(const std::string& what) { return load64(take(8, what)); }
  float f32(const std::string& what) {
    const std::uint32_t b = u32(what);
    float f;
    std::memcpy(&f, &b, 4);
    return f;
  }
  double f64(const std::string& what) {
    const std::uint64_t b = u64(what);
    double d;
    std::memcpy(&d, &b, 8);
    return d;
  }

  static std::uint16_t load16(const std::uint8_t* p) { return std::uint16_t(p[0] | p[1] << 8); }
  static std::uint32_t load32(const std::uint8_t* p) {
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
           std::uint32_t(p[3]) << 24;
  }
  static std::uint64_t load64(const std::uint8_t* p) {
    return std::uint64_t(load32(p)) | std::uint64_t(load32(p + 4)) << 32;
  }

 private:
  std::span<const std::uint8_t> bytes_;
  std::string name_;
  std::uint64_t pos_ = 0;
};

}  // namespace lobe
