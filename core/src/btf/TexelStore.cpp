#include "lobe/btf/TexelStore.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>

#include "lobe/util/ByteCursor.h"
#include "lobe/util/Error.h"
#include "lobe/util/Hash.h"
#include "lobe/util/Log.h"

namespace lobe {
namespace {

namespace fs = std::filesystem;

constexpr std::array<char, 8> kMagic = {'L', 'O', 'B', 'E', 'B', 'T', 'F', '1'};
constexpr std::uint32_t kVersion = 2;
constexpr std::uint64_t kAlignment = 4096;
constexpr std::uint32_t kMaxExtent = 65536;

// ---- Header ----

void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(std::uint8_t(v >> (8 * i)));
}
void putU64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(std::uint8_t(v >> (8 * i)));
}
template <typename T, typename Bits>
void putFloat(std::vector<std::uint8_t>& out, T value) {
  Bits bits;
  std::memcpy(&bits, &value, sizeof bits);
  if constexpr (sizeof(Bits) == 4)
    putU32(out, bits);
  else
    putU64(out, bits);
}

struct Header {
  int width = 0, height = 0, reductions = 0;
  std::uint64_t signature = 0;
  Sampling sampling;
};

// The header bytes, padded so the data starts at a multiple of kAlignment.
std::vector<std::uint8_t> encodeHeader(const Header& h) {
  const Sampling& s = h.sampling;
  std::vector<std::uint8_t> out(kMagic.begin(), kMagic.end());
  putU32(out, kVersion);
  putU32(out, 2);
  for (int e : {h.width, h.height, s.lightCount(), s.viewCount()}) putU32(out, std::uint32_t(e));
  putU64(out, h.signature);
  putU32(out, std::uint32_t(h.reductions));
  putU32(out, s.weights().empty() ? 0u : 1u);
  for (const auto* dirs : {&s.lights(), &s.views()})
    for (const Direction& d : *dirs) {
      putFloat<double, std::uint64_t>(out, d.thetaDeg);
      putFloat<double, std::uint64_t>(out, d.phiDeg);
    }
  for (float w : s.weights()) putFloat<float, std::uint32_t>(out, w);
  const std::uint64_t dataOffset = (out.size() + 8 + kAlignment - 1) / kAlignment * kAlignment;
  putU64(out, dataOffset);
  out.resize(dataOffset, 0);
  return out;
}

std::uint32_t extent(ByteCursor& c, const char* what) {
  const std::uint64_t at = c.position();
  const std::uint32_t v = c.u32(what);
  if (v == 0 || v > kMaxExtent)
    c.fail(std::string(what) + " " + std::to_string(v) + " is outside 1.." +
               std::to_string(kMaxExtent),
           at);
  return v;
}

// ---- Output file: a temporary that becomes `path` only when complete ----

class OutputFile {
 public:
  OutputFile(std::string path, std::uint64_t size) : path_(std::move(path)), tmp_(path_ + ".tmp") {
    std::error_code ec;
    fs::create_directories(fs::path(path_).parent_path(), ec);
    fd_ = ::open(tmp_.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw WorkError(path_ + ": cannot create " + tmp_ + ": " + std::strerror(errno));
    if (::ftruncate(fd_, off_t(size)) != 0) fail("cannot size the file");
  }
  ~OutputFile() {
    if (fd_ >= 0) {
      ::close(fd_);
      ::unlink(tmp_.c_str());
    }
  }
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::string& path() const { return path_; }

  // Thread-safe positioned write.
  void write(std::uint64_t offset, const void* data, std::size_t n) {
    const auto* p = static_cast<const char*>(data);
    while (n > 0) {
      const ssize_t w = ::pwrite(fd_, p, n, off_t(offset));
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) fail("write failed (disk full?)");
      p += w;
      n -= std::size_t(w);
      offset += std::uint64_t(w);
    }
  }

  // Flushes and renames into place; after this the destructor leaves it.
  void commit() {
    if (::fdatasync(fd_) != 0) fail("cannot flush");
    ::close(fd_);
    fd_ = -1;
    if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      ::unlink(tmp_.c_str());
      throw WorkError(path_ + ": cannot rename " + tmp_ + " into place: " + why);
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw WorkError(path_ + ": " + what + " (" + tmp_ + "): " + std::strerror(errno));
  }
  std::string path_, tmp_;
  int fd_ = -1;
};

}  // namespace

// ---- Writing ----

struct StoreWriter::File {
  File(const std::string& path, std::uint64_t size, std::size_t offset)
      : out(path, size), dataOffset(offset) {}
  OutputFile out;
  std::size_t dataOffset;
};

StoreWriter::StoreWriter(const std::string& path, int width, int height, const Sampling& sampling,
                         std::uint64_t signature, int reductions) {
  Header h;
  h.width = width;
  h.height = height;
  h.signature = signature;
  h.reductions = reductions;
  h.sampling = sampling;
  const std::vector<std::uint8_t> header = encodeHeader(h);
  const std::uint64_t dataBytes =
      std::uint64_t(width) * std::uint64_t(height) * std::uint64_t(sampling.pairCount()) * 6;
  file_ = std::make_unique<File>(path, header.size() + dataBytes, header.size());
  file_->out.write(0, header.data(), header.size());
}

StoreWriter::~StoreWriter() = default;

const std::string& StoreWriter::path() const {
  return file_->out.path();
}

void StoreWriter::write(std::size_t first, const Imath::half* values, std::size_t count) {
  file_->out.write(file_->dataOffset + first * 2, values, count * 2);
}

TexelStore StoreWriter::commit() {
  file_->out.commit();
  return TexelStore::open(file_->out.path());
}

namespace {

std::uint64_t fileSignature(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  struct stat st {};
  ::stat(path.c_str(), &st);
  Fnv1a h;
  h.add(fs::absolute(path, ec).string());
  h.add(std::uint64_t(size));
  h.add(std::uint64_t(st.st_mtim.tv_sec) * 1000000000ull + std::uint64_t(st.st_mtim.tv_nsec));
  return h.value();
}

}  // namespace

// ---- TexelStore ----

TexelStore TexelStore::open(const std::string& path) {
  TexelStore s;
  s.file_ = MappedFile(path);
  ByteCursor c(s.file_.bytes(), path);
  const std::uint8_t* magic = c.take(8, "magic");
  if (!std::equal(kMagic.begin(), kMagic.end(), magic))
    c.fail("not a Lobe Studio BTF store (wrong magic)", 0);
  const std::uint32_t version = c.u32("version");
  if (version != kVersion)
    c.fail("version " + std::to_string(version) + " is not a mappable store (need " +
               std::to_string(kVersion) + ")",
           8);
  if (const std::uint32_t scalar = c.u32("scalar size"); scalar != 2)
    c.fail("scalar size " + std::to_string(scalar) + " (need 2, half)", 12);
  s.width_ = int(extent(c, "width"));
  s.height_ = int(extent(c, "height"));
  const std::uint32_t nL = extent(c, "light count");
  const std::uint32_t nV = extent(c, "view count");
  s.signature_ = c.u64("signature");
  const std::uint64_t reductionsAt = c.position();
  const std::uint32_t reductions = c.u32("reductions");
  if (reductions > 32)
    c.fail("reductions " + std::to_string(reductions) + " is not 0..32", reductionsAt);
  s.reductions_ = int(reductions);
  const std::uint64_t flagAt = c.position();
  const std::uint32_t hasWeights = c.u32("weights flag");
  if (hasWeights > 1)
    c.fail("weights flag " + std::to_string(hasWeights) + " is not 0 or 1", flagAt);
  c.need((std::uint64_t(nL) + nV) * 16, "direction angles");
  auto directions = [&](std::uint32_t n, const char* kind) {
    std::vector<Direction> dirs;
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint64_t at = c.position();
      const double theta = c.f64("angles"), phi = c.f64("angles");
      if (!std::isfinite(theta) || !std::isfinite(phi) || theta < 0 || theta > 180 ||
          std::abs(phi) > 720)
        c.fail(std::string(kind) + " " + std::to_string(i) + " has invalid angles", at);
      dirs.push_back(Direction::fromDegrees(theta, phi));
    }
    return dirs;
  };
  auto lights = directions(nL, "light");
  auto views = directions(nV, "view");
  s.sampling_ = Sampling(std::move(lights), std::move(views));
  const std::uint64_t K = std::uint64_t(nL) * nV;
  if (K > std::uint64_t(std::numeric_limits<int>::max()) / 3 ||
      std::uint64_t(s.width_) * std::uint64_t(s.height_) >
          std::uint64_t(std::numeric_limits<int>::max()))
    c.fail("sizes too large", 16);
  if (hasWeights) {
    c.need(K * 4, "quadrature weights");
    std::vector<float> w(K);
    for (auto& x : w) {
      const std::uint64_t at = c.position();
      x = c.f32("quadrature weights");
      if (!std::isfinite(x) || x < 0) c.fail("a quadrature weight is negative or not finite", at);
    }
    s.sampling_.setWeights(std::move(w));
  }
  const std::uint64_t offsetAt = c.position();
  const std::uint64_t dataOffset = c.u64("data offset");
  if (dataOffset % kAlignment != 0 || dataOffset < c.position() || dataOffset > c.size())
    c.fail("data offset " + std::to_string(dataOffset) + " is not an aligned offset in the file",
           offsetAt);
  const std::uint64_t expected = std::uint64_t(s.width_) * std::uint64_t(s.height_) * K * 6;
  if (c.size() - dataOffset != expected)
    throw InputError(path + ": holds " + std::to_string(c.size() - dataOffset) +
                     " data bytes, expected " + std::to_string(expected) + " (truncated?)");
  s.data_ = reinterpret_cast<const Imath::half*>(s.file_.data() + dataOffset);
  return s;
}

void TexelStore::abrdf(int texel, float* out) const {
  const Imath::half* h = abrdf(texel);
  for (std::size_t i = 0, n = stride(); i < n; ++i) out[i] = float(h[i]);
}

void TexelStore::readPair(int k, float* rgb) const {
  const std::size_t s = stride();
  tbb::parallel_for(0, texelCount(), [&](int t) {
    const Imath::half* h = data_ + std::size_t(t) * s + std::size_t(k) * 3;
    for (int c = 0; c < 3; ++c) rgb[std::size_t(t) * 3 + std::size_t(c)] = float(h[c]);
  });
}

Btf TexelStore::load() const {
  return load(0, 0, width_, height_);
}

Btf TexelStore::load(int x0, int y0, int w, int h) const {
  if (x0 < 0 || y0 < 0 || w < 1 || h < 1 || x0 + w > width_ || y0 + h > height_)
    throw InputError(path() + ": window " + std::to_string(w) + "x" + std::to_string(h) + "+" +
                     std::to_string(x0) + "+" + std::to_string(y0) + " is outside the " +
                     std::to_string(width_) + "x" + std::to_string(height_) + " texels");
  Btf btf(w, h, sampling_);
  tbb::parallel_for(0, w * h,
                    [&](int i) { abrdf((y0 + i / w) * width_ + x0 + i % w, btf.abrdf(i)); });
  btf.name = path();
  return btf;
}

std::pair<float, float> TexelStore::valueRange() const {
  std::mutex m;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  tbb::parallel_for(tbb::blocked_range<int>(0, texelCount()),
                    [&](const tbb::blocked_range<int>& r) {
                      float a = std::numeric_limits<float>::infinity(), b = -a;
                      for (int t = r.begin(); t < r.end(); ++t) {
                        const Imath::half* h = abrdf(t);
                        for (std::size_t i = 0, n = stride(); i < n; ++i) {
                          const float v = float(h[i]);
                          a = std::min(a, v);
                          b = std::max(b, v);
                        }
                      }
                      std::lock_guard lock(m);
                      lo = std::min(lo, a);
                      hi = std::max(hi, b);
                    });
  return {lo, hi};
}

std::string cacheDirectory() {
  std::string dir;
  if (const char* d = std::getenv("LOBE_CACHE_DIR"); d && *d)
    dir = d;
  else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
    dir = std::string(x) + "/lobe-studio";
  else if (const char* home = std::getenv("HOME"); home && *home)
    dir = std::string(home) + "/.cache/lobe-studio";
  else
    dir = (fs::temp_directory_path() / "lobe-studio-cache").string();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw WorkError(dir + ": cannot create the cache directory: " + ec.message());
  return dir;
}

namespace {

std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace

std::string cachePath(std::uint64_t key, const std::string& suffix) {
  return cacheDirectory() + "/" + hex(key) + suffix;
}

bool openCurrentStore(const std::string& path, std::uint64_t signature, TexelStore& out) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  try {
    TexelStore s = TexelStore::open(path);
    if (s.sourceSignature() != signature) return false;
    out = std::move(s);
    return true;
  } catch (const InputError& e) {
    log::warning(std::string(e.what()) + " (rebuilding the cache)");
    return false;
  }
}

// ---- Pyramid ----

namespace {

// Level r+1 from level r: each texel averages the 2x2 block (an odd last
// row or column averages the 1 or 2 texels that exist), in float. Streams
// output rows in chunks, so memory stays at a few rows of each level.
TexelStore reduce(const TexelStore& fine, const std::string& path, std::uint64_t signature,
                  const StoreBuildOptions& options) {
  const int W = fine.width(), H = fine.height();
  const int w = (W + 1) / 2, h = (H + 1) / 2;
  StoreWriter out(path, w, h, fine.sampling(), signature, fine.reductions() + 1);
  const std::size_t S = fine.stride();
  const std::size_t rowBytes = std::size_t(w) * S * (4 + 2);
  const std::size_t workers = std::size_t(tbb::this_task_arena::max_concurrency());
  const int chunk = int(std::clamp<std::size_t>(options.memoryBudgetBytes / (workers * rowBytes), 1,
                                                std::size_t(std::max(1, h / int(workers)))));
  const int chunks = (h + chunk - 1) / chunk;
  tbb::parallel_for(0, chunks, [&](int c) {
    const int y0 = c * chunk, rows = std::min(chunk, h - y0);
    std::vector<float> sum(S);
    std::vector<Imath::half> halves(std::size_t(rows) * std::size_t(w) * S);
    for (int y = y0; y < y0 + rows; ++y)
      for (int x = 0; x < w; ++x) {
        std::fill(sum.begin(), sum.end(), 0.0f);
        int n = 0;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const int fx = 2 * x + dx, fy = 2 * y + dy;
            if (fx >= W || fy >= H) continue;
            const Imath::half* src = fine.abrdf(fy * W + fx);
            for (std::size_t i = 0; i < S; ++i) sum[i] += float(src[i]);
            ++n;
          }
        Imath::half* dst = halves.data() + (std::size_t(y - y0) * w + x) * S;
        for (std::size_t i = 0; i < S; ++i) dst[i] = Imath::half(sum[i] / float(n));
      }
    out.write(std::size_t(y0) * w * S, halves.data(), halves.size());
  });
  return out.commit();
}

}  // namespace

Pyramid Pyramid::build(TexelStore finest, const StoreBuildOptions& options) {
  std::uint64_t base = finest.sourceSignature();
  if (base == 0) base = fileSignature(finest.path());
  // Files are named after the finest level's path, so a changed input
  // replaces its old levels; the signature says whether they are current.
  Fnv1a key;
  std::error_code ec;
  key.add(fs::absolute(finest.path(), ec).string());
  key.add(std::uint64_t(finest.reductions()));
  const std::string stem = cachePath(key.value(), "");
  std::vector<TexelStore> finestFirst;
  finestFirst.push_back(std::move(finest));
  while (finestFirst.back().width() > 1 || finestFirst.back().height() > 1) {
    const TexelStore& fine = finestFirst.back();
    const int r = int(finestFirst.size());
    Fnv1a sig;
    sig.add(base);
    sig.add(std::uint64_t(r));
    const std::string path = stem + ".r" + std::to_string(r) + ".lbtf";
    TexelStore coarse;
    if (!openCurrentStore(path, sig.value(), coarse))
      coarse = reduce(fine, path, sig.value(), options);
    finestFirst.push_back(std::move(coarse));
  }
  Pyramid p;
  p.levels_.assign(std::make_move_iterator(finestFirst.rbegin()),
                   std::make_move_iterator(finestFirst.rend()));
  return p;
}

}  // namespace lobe
