#include "lobe/io/Input.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <numbers>

#include "lobe/io/StoreBuild.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"
#include "lobe/util/Hash.h"
#include "lobe/util/Log.h"

namespace lobe::io {
namespace {

// A generated sample that is generated only when its data is read: when the
// texel store cache (openCachedStore: the cache directory, keyed by the spec,
// the signature of the generator's version and parameters, written by a
// rename, checked on open, rebuilt when stale or damaged) already holds it, a
// start reads that instead of spending seconds in the generator.
class GeneratedSource final : public BtfSource {
 public:
  GeneratedSource(synth::MaterialSpec spec, std::string name, std::uint64_t signature)
      : spec_(std::move(spec)), signature_(signature) {
    format_ = "generated";
    path_ = std::move(name);
    width_ = spec_.width;
    height_ = spec_.height;
    sampling_ = Sampling::ubo2003();  // synth::generate's
  }
  bool pairMajor() const override { return false; }
  void readPair(int k, float* rgb) const override { data().readPair(k, rgb); }
  void readTexelRows(int y0, int rows, float* out) const override {
    data().readTexelRows(y0, rows, out);
  }
  std::uint64_t signature() const override { return signature_; }

 private:
  const BtfSource& data() const {
    std::call_once(generated_, [this] {
      log::debug(path_ + ": generating the sample");
      Btf btf = synth::generate(spec_, sampling_);
      btf.name = path_;
      data_ = ownedMemorySource(std::move(btf), format_, signature_);
    });
    return *data_;
  }
  synth::MaterialSpec spec_;
  std::uint64_t signature_;
  mutable std::once_flag generated_;
  mutable std::unique_ptr<BtfSource> data_;
};

std::unique_ptr<BtfSource> openGenerated(const std::string& spec) {
  synth::MaterialSpec m;
  std::string name = spec.substr(1);
  const auto colon = name.find(':');
  if (colon != std::string::npos) {
    const std::string size = name.substr(colon + 1);
    char* end = nullptr;
    const long n = std::strtol(size.c_str(), &end, 10);
    if (size.empty() || *end || n < 1 || n > 4096)
      throw InputError(spec + ": size must be an integer in 1..4096");
    m.width = m.height = int(n);
    name = name.substr(0, colon);
  }
  const auto names = synth::materialNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InputError(spec + ": unknown material (known: " + list + ")");
  }
  m.name = name;
  // The generator is a pure function of the spec, its version and the code version.
  Fnv1a sig;
  sig.add(std::string_view("generated"));
  sig.add(spec);
  sig.add(std::uint64_t(synth::kGeneratorVersion));
  sig.add(std::string_view(LOBE_VERSION));
  return std::make_unique<GeneratedSource>(std::move(m), spec, sig.value());
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

}  // namespace

std::unique_ptr<BtfSource> openInput(const std::string& spec, const ReadOptions& options) {
  if (!spec.empty() && spec[0] == '@') return openGenerated(spec);
  return openSource(spec, options);
}

TexelStore inputStore(const BtfSource& source, const StoreBuildOptions& options) {
  if (source.format() == "native" && source.isMappedStore()) return TexelStore::open(source.path());
  StoreBuildOptions o = options;
  // LOBE_MEMORY_BUDGET_MB bounds the buffers of a store build (docs/INPUT.md), for
  // machines with less memory than the 2 GiB default and for the memory test.
  if (const char* mb = std::getenv("LOBE_MEMORY_BUDGET_MB"); mb && *mb) {
    char* end = nullptr;
    const double v = std::strtod(mb, &end);
    if (*end != '\0' || !(v >= 1.0) || v > 1e7)
      throw InputError(std::string("LOBE_MEMORY_BUDGET_MB: '") + mb +
                       "' is not a size in MiB of at least 1");
    o.memoryBudgetBytes = std::size_t(v * 1024.0 * 1024.0);
  }
  return openCachedStore(source, o);
}

NearestPair nearestPair(const Sampling& s, const Direction& light, const Direction& view) {
  NearestPair best;
  best.lightMissDeg = best.viewMissDeg = 1e9;
  for (int l = 0; l < s.lightCount(); ++l) {
    const double d = angleDeg(s.lights()[std::size_t(l)].w, light.w);
    if (d < best.lightMissDeg) {
      best.lightMissDeg = d;
      best.light = l;
    }
  }
  for (int v = 0; v < s.viewCount(); ++v) {
    const double d = angleDeg(s.views()[std::size_t(v)].w, view.w);
    if (d < best.viewMissDeg) {
      best.viewMissDeg = d;
      best.view = v;
    }
  }
  best.k = s.pairIndex(best.light, best.view);
  return best;
}

}  // namespace lobe::io
