#include "lobe/io/BtfSource.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/io/NativeStore.h"
#include "lobe/util/Error.h"
#include "lobe/util/Hash.h"

namespace lobe::io {
namespace {

namespace fs = std::filesystem;

// A Btf in memory, borrowed or owned.
class MemorySource final : public BtfSource {
 public:
  MemorySource(const Btf& btf, std::string format, std::uint64_t signature)
      : btf_(&btf), signature_(signature) {
    init(std::move(format));
  }
  struct Owned {};
  MemorySource(Owned, Btf owned, std::string format, std::uint64_t signature)
      : owned_(std::move(owned)), btf_(&owned_), signature_(signature) {
    init(std::move(format));
  }

  bool pairMajor() const override { return false; }
  void readPair(int k, float* rgb) const override {
    for (int t = 0; t < btf_->texelCount(); ++t)
      for (int c = 0; c < 3; ++c) rgb[std::size_t(t) * 3 + std::size_t(c)] = btf_->at(t, k, c);
  }
  void readTexelRows(int y0, int rows, float* out) const override {
    const std::size_t n = std::size_t(rows) * std::size_t(width_) * btf_->stride();
    const float* src = btf_->abrdf(y0 * width_);
    std::copy(src, src + n, out);
  }
  std::uint64_t signature() const override { return signature_; }

 private:
  void init(std::string format) {
    format_ = std::move(format);
    path_ = btf_->name;
    width_ = btf_->width();
    height_ = btf_->height();
    sampling_ = btf_->sampling();
  }
  Btf owned_;
  const Btf* btf_;
  std::uint64_t signature_;
};

// A mappable (version 2) native store read as a source.
class StoreSource final : public BtfSource {
 public:
  explicit StoreSource(TexelStore store) : store_(std::move(store)) {
    format_ = "native";
    path_ = store_.path();
    width_ = store_.width();
    height_ = store_.height();
    sampling_ = store_.sampling();
  }
  bool pairMajor() const override { return false; }
  void readPair(int k, float* rgb) const override { store_.readPair(k, rgb); }
  void readTexelRows(int y0, int rows, float* out) const override {
    for (int t = y0 * width_, end = (y0 + rows) * width_; t < end; ++t)
      store_.abrdf(t, out + std::size_t(t - y0 * width_) * store_.stride());
  }
  std::uint64_t signature() const override { return store_.sourceSignature(); }
  bool isMappedStore() const override { return true; }

 private:
  TexelStore store_;
};

std::uint32_t nativeVersion(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 12> b{};
  if (!in.read(reinterpret_cast<char*>(b.data()), b.size())) return 0;
  return std::uint32_t(b[8]) | std::uint32_t(b[9]) << 8 | std::uint32_t(b[10]) << 16 |
         std::uint32_t(b[11]) << 24;
}

}  // namespace

void BtfSource::readTexelRows(int y0, int rows, float* out) const {
  const int K = pairCount();
  const std::size_t stride = std::size_t(K) * 3;
  std::vector<float> image(std::size_t(texelCount()) * 3);
  for (int k = 0; k < K; ++k) {
    readPair(k, image.data());
    for (int t = y0 * width_, end = (y0 + rows) * width_; t < end; ++t)
      for (int c = 0; c < 3; ++c)
        out[std::size_t(t - y0 * width_) * stride + std::size_t(k) * 3 + std::size_t(c)] =
            image[std::size_t(t) * 3 + std::size_t(c)];
  }
}

std::unique_ptr<BtfSource> memorySource(const Btf& btf, std::string format,
                                        std::uint64_t signature) {
  return std::make_unique<MemorySource>(btf, std::move(format), signature);
}

std::unique_ptr<BtfSource> ownedMemorySource(Btf btf, std::string format, std::uint64_t signature) {
  return std::make_unique<MemorySource>(MemorySource::Owned{}, std::move(btf), std::move(format),
                                        signature);
}

std::unique_ptr<BtfSource> openSource(const std::string& path, const ReadOptions& options) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file or directory");
  if (fs::is_directory(path, ec)) {
    // `lobe sample -o DIR` in the btf and native layouts writes DIR/btf.btf or
    // DIR/btf.lbtf: a folder holding exactly one such file stands for that file.
    std::vector<fs::path> stores;
    for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
      const std::string ext = e.path().extension().string();
      if (e.is_regular_file(ec) && (ext == ".lbtf" || ext == ".btf")) stores.push_back(e.path());
    }
    if (stores.size() == 1) return openSource(stores[0].string(), options);
    return openImageFolder(path, options);
  }
  if (looksLikeNative(path)) {
    if (nativeVersion(path) == 1) {
      Btf btf = readNative(path);
      // Version 1 is read whole; its signature is the file's identity.
      Fnv1a sig;
      sig.add(fs::absolute(path, ec).string());
      sig.add(std::uint64_t(fs::file_size(path, ec)));
      sig.add(std::uint64_t(fs::last_write_time(path, ec).time_since_epoch().count()));
      return std::make_unique<MemorySource>(MemorySource::Owned{}, std::move(btf), "native",
                                            sig.value());
    }
    return std::make_unique<StoreSource>(TexelStore::open(path));
  }
  if (looksLikeUbo2014(path)) return openUbo2014(path, options);
  throw InputError(path +
                   ": not a recognised BTF (expected an image folder, a UBO2014 .btf or a "
                   "native .lbtf store)");
}

}  // namespace lobe::io
