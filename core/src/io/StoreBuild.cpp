#include "lobe/io/StoreBuild.h"

#include <Imath/half.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <vector>

#include "lobe/util/Error.h"
#include "lobe/util/Hash.h"
#include "lobe/util/Log.h"

namespace lobe::io {
namespace {

namespace fs = std::filesystem;

constexpr float kHalfMax = 65504.0f;

// Half with clamping to the finite range; a non-finite value is bad input.
struct HalfConverter {
  std::atomic<std::size_t> clamped{0};
  const BtfSource* source = nullptr;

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
void buildFromPairs(const BtfSource& src, StoreWriter& out, const StoreBuildOptions& options,
                    HalfConverter& toHalf) {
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
      const std::size_t record = std::size_t(K) * 3, slice = std::size_t(n) * 3;
      if (n == K) {
        out.write(t0 * record, block.data(), (t1 - t0) * record);
      } else {
        for (std::size_t t = t0; t < t1; ++t)
          out.write(t * record + std::size_t(k0) * 3, block.data() + (t - t0) * slice, slice);
      }
    });
    gate.advance(std::size_t(n));
    throwIfCancelled(gate, out.path());
  }
}

// Bands of texel rows, each converted and written in one sequential piece.
void buildFromRows(const BtfSource& src, StoreWriter& out, const StoreBuildOptions& options,
                   HalfConverter& toHalf) {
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
    out.write(std::size_t(y0) * rowValues, halves.data(), halves.size());
    gate.advance(std::size_t(rows));
  });
  throwIfCancelled(gate, out.path());
}

}  // namespace

TexelStore buildStore(const BtfSource& source, const std::string& path,
                      const StoreBuildOptions& options) {
  StoreWriter out(path, source.width(), source.height(), source.sampling(), source.signature());
  HalfConverter toHalf;
  toHalf.source = &source;
  if (source.pairMajor())
    buildFromPairs(source, out, options, toHalf);
  else
    buildFromRows(source, out, options, toHalf);
  if (toHalf.clamped > 0)
    log::warning(source.path() + ": " + std::to_string(toHalf.clamped.load()) +
                 " values above 65504 were clamped to half's range");
  return out.commit();
}

TexelStore writeStore(const Btf& btf, const std::string& path, std::uint64_t signature,
                      int reductions) {
  const auto source = memorySource(btf, "native", signature);
  StoreWriter out(path, btf.width(), btf.height(), btf.sampling(), signature, reductions);
  HalfConverter toHalf;
  toHalf.source = source.get();
  buildFromRows(*source, out, StoreBuildOptions{}, toHalf);
  return out.commit();
}

TexelStore openCachedStore(const BtfSource& source, const StoreBuildOptions& options) {
  // One cache file per input path: a changed input replaces its old cache.
  Fnv1a key;
  std::error_code ec;
  key.add(fs::absolute(source.path(), ec).string());
  const std::string path = cachePath(key.value(), ".lbtf");
  TexelStore store;
  if (openCurrentStore(path, source.signature(), store)) {
    log::debug(source.path() + ": reusing the texel store " + path);
    return store;
  }
  log::info(source.path() + ": building the texel store " + path);
  return buildStore(source, path, options);
}

}  // namespace lobe::io
