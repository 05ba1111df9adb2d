#include "Base64.h"

namespace lobe::exports {

std::string base64(const std::vector<unsigned char>& data) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string s;
  for (std::size_t i = 0; i < data.size(); i += 3) {
    const unsigned v = unsigned(data[i]) << 16 | (i + 1 < data.size() ? data[i + 1] << 8 : 0) |
                       (i + 2 < data.size() ? data[i + 2] : 0);
    s += k[(v >> 18) & 63];
    s += k[(v >> 12) & 63];
    s += i + 1 < data.size() ? k[(v >> 6) & 63] : '=';
    s += i + 2 < data.size() ? k[v & 63] : '=';
  }
  return s;
}

}  // namespace lobe::exports
