#include "lobe/project/Container.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "lobe/util/ByteCursor.h"
#include "lobe/util/Error.h"
#include "lobe/util/Hash.h"
#include "lobe/util/MappedFile.h"

namespace lobe {
namespace {

constexpr std::array<char, 8> kMagic = {'L', 'O', 'B', 'E', 'P', 'R', 'J', '2'};

void putU64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(char(std::uint8_t(v >> (8 * i))));
}

}  // namespace

const std::vector<double>* Container::block(const std::string& name) const {
  for (const auto& [n, v] : blocks)
    if (n == name) return &v;
  return nullptr;
}

void writeContainer(const std::string& path, const Container& c) {
  nlohmann::json meta = c.meta;
  meta["blocks"] = nlohmann::json::array();
  for (const auto& [name, values] : c.blocks)
    meta["blocks"].push_back({{"name", name}, {"count", values.size()}});
  const std::string text = meta.dump();
  std::string bytes(kMagic.begin(), kMagic.end());
  putU64(bytes, text.size());
  bytes += text;
  bytes.resize((bytes.size() + 7) / 8 * 8, '\0');
  for (const auto& block : c.blocks) {
    const std::size_t at = bytes.size();
    bytes.resize(at + block.second.size() * 8);
    // Little endian is the host order on every platform we build for.
    static_assert(std::endian::native == std::endian::little);
    if (!block.second.empty())
      std::memcpy(bytes.data() + at, block.second.data(), block.second.size() * 8);
  }
  Fnv1a h;
  h.add(bytes.data(), bytes.size());
  putU64(bytes, h.value());

  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw WorkError(path + ": cannot create " + tmp + ": " + std::strerror(errno));
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw WorkError(path + ": writing " + tmp + " failed: " + why);
    }
    p += w;
    left -= std::size_t(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw WorkError(path + ": cannot flush " + tmp);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw WorkError(path + ": cannot rename " + tmp + " into place: " + why);
  }
  // The rename itself must reach the disk before we call the save done.
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

Container readContainer(const std::string& path) {
  const MappedFile file(path);
  ByteCursor c(file.bytes(), path);
  const std::uint8_t* magic = c.take(8, "magic");
  if (!std::equal(kMagic.begin(), kMagic.end(), magic))
    c.fail("not a Lobe Studio project or checkpoint (wrong magic)", 0);
  if (file.size() < 24) c.fail("truncated", file.size());
  Fnv1a h;
  h.add(file.data(), file.size() - 8);
  if (h.value() != ByteCursor::load64(file.data() + file.size() - 8))
    throw InputError(path + ": damaged or truncated (checksum mismatch)");
  const std::uint64_t textBytes = c.u64("JSON length");
  const std::uint8_t* text = c.take(textBytes, "JSON text");
  Container out;
  try {
    out.meta = nlohmann::json::parse(text, text + textBytes);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": malformed description (" + std::string(e.what()) + ")");
  }
  c.seek((c.position() + 7) / 8 * 8);
  try {
    for (const auto& b : out.meta.at("blocks")) {
      const std::string name = b.at("name").get<std::string>();
      const std::uint64_t n = b.at("count").get<std::uint64_t>();
      if (n > (c.remaining() - 8) / 8) c.fail("block '" + name + "' is truncated");
      std::vector<double> values(n);
      if (n) std::memcpy(values.data(), c.take(n * 8, name), n * 8);
      out.blocks.emplace_back(name, std::move(values));
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": malformed block list (" + std::string(e.what()) + ")");
  }
  return out;
}

bool looksLikeContainer(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> m{};
  return in.read(m.data(), 8) && m == kMagic;
}

}  // namespace lobe
