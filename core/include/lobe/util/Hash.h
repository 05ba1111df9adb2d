#pragma once
// FNV-1a, 64 bit: cache keys and input signatures (not cryptographic).

#include <cstdint>
#include <string_view>

namespace lobe {

class Fnv1a {
 public:
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= p[i];
      h_ *= 1099511628211ull;
    }
  }
  void add(std::string_view s) {
    add(s.data(), s.size());
    add(std::uint64_t(s.size()));  // so ("ab","c") and ("a","bc") differ
  }
  void add(std::uint64_t v) {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    add(b, 8);
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 14695981039346656037ull;
};

}  // namespace lobe
