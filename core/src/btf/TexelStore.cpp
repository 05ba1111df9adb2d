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

#include "lobe/io/BtfSource.h"
#include "lobe/io/ByteCursor.h"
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
constexpr float kHalfMax = 65504.0f;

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

std::uint32_t extent(io::ByteCursor& c, const char* what) {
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

// Half with clamping to the finite range; a non-finite value is bad input.
struct HalfConverter {
  std::atomic<std::size_t> clamped{0};
  const io::BtfSource* source = nullptr;

  Imath::half operator()(float v, std::size_t texel, int k) {
    if (!std::isfinite(v))
      throw InputError(source->path() + ": non-finite value at texel " + std::to_string(texel) +
                       ", pair " + std::to_string(k));
    if (std::abs(v) > kHalfMax) {
      clamped.fetch_add(1, std::memory_order_relaxed);
      v = std::copysign(kHalfMax, v);
    }
    return Imath::half(v);
  }
};

class ProgressGate {
 public:
  ProgressGate(const StoreBuildOptions& options, std::size_t total)
      : options_(options), total_(total) {}
  // Called from worker threads; serialises the callback.
  void advance(std::size_t n) {
    const std::size_t d = done_.fetch_add(n) + n;
    if (!options_.progress) return;
    std::lock_guard lock(mutex_);
    if (!cancelled_ && !options_.progress(d, total_)) cancelled_ = true;
  }
  bool cancelled() const {
    std::lock_guard lock(mutex_);
    return cancelled_;
  }

 private:
  const StoreBuildOptions& options_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
  mutable std::mutex mutex_;
  bool cancelled_ = false;
};

void throwIfCancelled(const ProgressGate& gate, const std::string& path) {
  if (gate.cancelled()) throw WorkError(path + ": building the texel store was cancelled");
}

// Images (one per pair) in batches of consecutive pairs: decode the batch in
// parallel, then transpose each block of texels and write its slice of every
// texel's record. With the whole of K in one batch the writes are sequential.
void buildFromPairs(const io::BtfSource& src, OutputFile& out, std::uint64_t dataOffset,
                    const StoreBuildOptions& options, HalfConverter& toHalf) {
  const std::size_t T = std::size_t(src.texelCount());
  const int K = src.pairCount();
  const std::size_t imageHalfBytes = T * 3 * 2, imageFloatBytes = T * 3 * 4;
  const std::size_t workers = std::size_t(tbb::this_task_arena::max_concurrency());
  const std::size_t scratch = workers * imageFloatBytes;
  const std::size_t budget =
      options.memoryBudgetBytes > scratch ? options.memoryBudgetBytes - scratch : 0;
  const int batch = int(std::clamp<std::size_t>(budget / imageHalfBytes, 1, std::size_t(K)));
  log::debug(src.path() + ": transposing " + std::to_string(K) + " images in batches of " +
             std::to_string(batch));

  std::vector<Imath::half> images(std::size_t(batch) * T * 3);
  constexpr std::size_t kTexelBlock = 64;
  ProgressGate gate(options, std::size_t(K) * 2);
  for (int k0 = 0; k0 < K; k0 += batch) {
    const int n = std::min(batch, K - k0);
    tbb::parallel_for(0, n, [&](int i) {
      if (gate.cancelled()) return;
      thread_local std::vector<float> rgb;
      rgb.resize(T * 3);
      src.readPair(k0 + i, rgb.data());
      Imath::half* dst = images.data() + std::size_t(i) * T * 3;
      for (std::size_t j = 0; j < T * 3; ++j) dst[j] = toHalf(rgb[j], j / 3, k0 + i);
      gate.advance(1);
    });
    throwIfCancelled(gate, out.path());
    const std::size_t blocks = (T + kTexelBlock - 1) / kTexelBlock;
    tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
      const std::size_t t0 = b * kTexelBlock, t1 = std::min(T, t0 + kTexelBlock);
      thread_local std::vector<Imath::half> block;
      block.resize(kTexelBlock * std::size_t(n) * 3);
      for (int i = 0; i < n; ++i) {
        const Imath::half* img = images.data() + std::size_t(i) * T * 3;
        for (std::size_t t = t0; t < t1; ++t) {
          Imath::half* d = block.data() + ((t - t0) * std::size_t(n) + std::size_t(i)) * 3;
          d[0] = img[t * 3];
          d[1] = img[t * 3 + 1];
          d[2] = img[t * 3 + 2];
        }
      }
      const std::size_t recordBytes = std::size_t(K) * 6, sliceBytes = std::size_t(n) * 6;
      if (n == K) {
        out.write(dataOffset + t0 * recordBytes, block.data(), (t1 - t0) * recordBytes);
      } else {
        for (std::size_t t = t0; t < t1; ++t)
          out.write(dataOffset + t * recordBytes + std::size_t(k0) * 6,
                    block.data() + (t - t0) * std::size_t(n) * 3, sliceBytes);
      }
    });
    gate.advance(std::size_t(n));
    throwIfCancelled(gate, out.path());
  }
}

// Bands of texel rows, each converted and written in one sequential piece.
void buildFromRows(const io::BtfSource& src, OutputFile& out, std::uint64_t dataOffset,
                   const StoreBuildOptions& options, HalfConverter& toHalf) {
  const int W = src.width(), H = src.height(), K = src.pairCount();
  const std::size_t rowValues = std::size_t(W) * std::size_t(K) * 3;
  const std::size_t rowBytes = rowValues * (4 + 2);
  const std::size_t workers = std::size_t(tbb::this_task_arena::max_concurrency());
  // Each worker holds one chunk of rows; at least one row each.
  const int chunk = int(std::clamp<std::size_t>(options.memoryBudgetBytes / (workers * rowBytes), 1,
                                                std::size_t(std::max(1, H / int(workers)))));
  log::debug(src.path() + ": converting texel rows in chunks of " + std::to_string(chunk));
  const int chunks = (H + chunk - 1) / chunk;
  ProgressGate gate(options, std::size_t(H));
  tbb::parallel_for(0, chunks, [&](int c) {
    if (gate.cancelled()) return;
    const int y0 = c * chunk, rows = std::min(chunk, H - y0);
    std::vector<float> values(std::size_t(rows) * rowValues);
    src.readTexelRows(y0, rows, values.data());
    std::vector<Imath::half> halves(values.size());
    const std::size_t stride = std::size_t(K) * 3;
    for (std::size_t i = 0; i < values.size(); ++i)
      halves[i] = toHalf(values[i], std::size_t(y0) * W + i / stride, int(i % stride / 3));
    out.write(dataOffset + std::size_t(y0) * rowValues * 2, halves.data(), halves.size() * 2);
    gate.advance(std::size_t(rows));
  });
  throwIfCancelled(gate, out.path());
}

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
  io::ByteCursor c(s.file_.bytes(), path);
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

// ---- Building ----

TexelStore buildStore(const io::BtfSource& source, const std::string& path,
                      const StoreBuildOptions& options) {
  Header h;
  h.width = source.width();
  h.height = source.height();
  h.signature = source.signature();
  h.sampling = source.sampling();
  const std::vector<std::uint8_t> header = encodeHeader(h);
  const std::uint64_t dataBytes = std::uint64_t(source.texelCount()) * source.pairCount() * 6;
  {
    OutputFile out(path, header.size() + dataBytes);
    out.write(0, header.data(), header.size());
    HalfConverter toHalf;
    toHalf.source = &source;
    if (source.pairMajor())
      buildFromPairs(source, out, header.size(), options, toHalf);
    else
      buildFromRows(source, out, header.size(), options, toHalf);
    if (toHalf.clamped > 0)
      log::warning(source.path() + ": " + std::to_string(toHalf.clamped.load()) +
                   " values above 65504 were clamped to half's range");
    out.commit();
  }
  return TexelStore::open(path);
}

TexelStore writeStore(const Btf& btf, const std::string& path, std::uint64_t signature,
                      int reductions) {
  const auto source = io::memorySource(btf, "native", signature);
  Header h;
  h.width = btf.width();
  h.height = btf.height();
  h.signature = signature;
  h.reductions = reductions;
  h.sampling = btf.sampling();
  const std::vector<std::uint8_t> header = encodeHeader(h);
  OutputFile out(path, header.size() + btf.data().size() * 2);
  out.write(0, header.data(), header.size());
  HalfConverter toHalf;
  toHalf.source = source.get();
  buildFromRows(*source, out, header.size(), StoreBuildOptions{}, toHalf);
  out.commit();
  return TexelStore::open(path);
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

// A cached store if it exists, is complete and carries `signature`.
bool tryOpenCached(const std::string& path, std::uint64_t signature, TexelStore& out) {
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

}  // namespace

TexelStore openCachedStore(const io::BtfSource& source, const StoreBuildOptions& options) {
  // One cache file per input path: a changed input replaces its old cache.
  Fnv1a key;
  std::error_code ec;
  key.add(fs::absolute(source.path(), ec).string());
  const std::string path = cacheDirectory() + "/" + hex(key.value()) + ".lbtf";
  TexelStore store;
  if (tryOpenCached(path, source.signature(), store)) {
    log::debug(source.path() + ": reusing the texel store " + path);
    return store;
  }
  log::info(source.path() + ": building the texel store " + path);
  return buildStore(source, path, options);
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
  Header hd;
  hd.width = w;
  hd.height = h;
  hd.signature = signature;
  hd.reductions = fine.reductions() + 1;
  hd.sampling = fine.sampling();
  const std::vector<std::uint8_t> header = encodeHeader(hd);
  const std::size_t S = fine.stride();
  OutputFile out(path, header.size() + std::size_t(w) * std::size_t(h) * S * 2);
  out.write(0, header.data(), header.size());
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
    out.write(header.size() + std::size_t(y0) * w * S * 2, halves.data(), halves.size() * 2);
  });
  out.commit();
  return TexelStore::open(path);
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
  const std::string stem = cacheDirectory() + "/" + hex(key.value());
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
    if (!tryOpenCached(path, sig.value(), coarse))
      coarse = reduce(fine, path, sig.value(), options);
    finestFirst.push_back(std::move(coarse));
  }
  Pyramid p;
  p.levels_.assign(std::make_move_iterator(finestFirst.rbegin()),
                   std::make_move_iterator(finestFirst.rend()));
  return p;
}

}  // namespace lobe
