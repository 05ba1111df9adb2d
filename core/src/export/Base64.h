#pragma once
// Base64 (RFC 4648, the standard alphabet, '=' padding), for glTF's data URIs.

#include <string>
#include <vector>

namespace lobe::exports {

std::string base64(const std::vector<unsigned char>& data);

}  // namespace lobe::exports
