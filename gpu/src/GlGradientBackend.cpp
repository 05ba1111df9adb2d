#include "lobe/gpu/GlGradientBackend.h"

#include "GlGradientEngine.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "lobe/btf/Btf.h"
#include "lobe/model/ModelConstants.h"
#include "lobe/util/Log.h"

// How the work is split, and why (the shaders' headers say how one item is reduced).
//
//  - bind() copies the BTF once into buffer textures: the K direction pairs with
//    their weights (GlPair), and rho of each texel as Btf stores it (pair-major,
//    channel fastest), in pages of whole texels so that no buffer texture exceeds
//    GL_MAX_TEXTURE_BUFFER_SIZE. Parameters and results are the only traffic after.
//  - A call groups its items by page and by "gradient or value only", packs each
//    group's parameters in float (mu, xiHat and lambda, alpha: what the model reads,
//    with xi normalised in double here, as CpuGradientBackend's Unpacked does) and
//    runs one dispatch per group, one workgroup per item, split at
//    GlGradientLimits::itemsPerDispatch.
//  - The shaders return per-item sums in double. The dE/dxi projection
//    lambda (I - xiHat xiHat^T) S / |xi| is applied here, in double, once per texel.

namespace lobe::gpu {

namespace {

// Mirrors of shaders/fit/texel.glsl. A pair is two RGBA32F texels of a buffer
// texture, (l, w) and (v, 0); rho is the RGB32F texture of Btf::abrdf's floats.
struct GlPair {
  float l[3];
  float w;  // quadrature weight w_k of Eq. (10)
  float v[3];
  float unused;
};
static_assert(sizeof(GlPair) == 32 && offsetof(GlPair, w) == 12 && offsetof(GlPair, v) == 16,
              "GlPair is two RGBA32F texels: (l, w), (v, 0)");
static_assert(sizeof(float[Btf::kChannels]) == 12, "rho is one RGB32F texel per pair");

// One item's record, a std430 vec4[] (16-byte stride): mu_j, then (xiHat_jn,
// lambda_jn), then alpha_n, a vec4 each.
struct GlMu {
  float mu[3];
  float unused;
};
struct GlCentre {
  float xiHat[3];
  float lambda;
};
struct GlAlpha {
  float alpha[2];
  float unused[2];
};
static_assert(sizeof(GlMu) == 16 && sizeof(GlCentre) == 16 && sizeof(GlAlpha) == 16,
              "every record entry is one vec4");
static_assert(offsetof(GlCentre, lambda) == 12, "lambda is the .w of its centre's vec4");
// The item texels are a std430 int[] (stride 4).
static_assert(sizeof(std::int32_t) == 4);

// The texture units (LOBE_UNIT_*) and SSBO binding points (LOBE_BINDING_*) of
// texel.glsl, gradient.comp and mu_system.comp.
enum TextureUnit : int { kPairsUnit = 0, kRhoUnit = 1 };
enum Binding : int { kParams = 0, kTexels = 1, kResult = 2 };

// Offsets (in vec4s) of one item's record.
struct ParamRecord {
  int mu, centre, alpha, stride;
  explicit ParamRecord(const ParameterLayout& L)
      : mu(0), centre(L.J), alpha(L.J + L.J * L.Np), stride(L.J + L.J * L.Np + L.Np) {}
};

// Where gradient.comp writes each block's sums in an item's row of doubles: E at 0,
// then the requested blocks only (-1: absent), so a value-only row is one double.
struct GradientRow {
  int mu = -1, lambda = -1, S = -1, alpha = -1, stride = 1;
  GradientRow(const ParameterLayout& L, BlockMask m) {
    if (m.has(Block::Mu)) mu = std::exchange(stride, stride + 3 * L.J);
    if (m.has(Block::Lambda)) lambda = std::exchange(stride, stride + L.J * L.Np);
    if (m.has(Block::Xi)) S = std::exchange(stride, stride + 3 * L.J * L.Np);
    if (m.has(Block::Alpha)) alpha = std::exchange(stride, stride + 2 * L.Np);
  }
};

// mu_system.comp's row: the upper triangle of A row by row, then B (J x 3).
int muSystemRow(const ParameterLayout& L) {
  return L.J * (L.J + 1) / 2 + 3 * L.J;
}

// Program kinds: the gradient mask bits (0 = value only), or the mu system.
constexpr int kMuSystemKind = 16;

constexpr int kMaxVariates = 8;  // FitSettings::validate() allows Np in 1..8
// Samples a thread adds in float before it adds the partials into its double totals
// (the tests' tolerance counts on at most 32 terms per float sum). LOBE_FLUSH_SAMPLES.
constexpr int kFlushSamples = 32;

// Threads per workgroup (one workgroup per item), LOBE_THREADS. On a GPU 256: a
// multiple of every warp or wave (32, 64), enough to hide latency, and each thread
// then adds ceil(6561 / 256) = 26 UBO2003 samples. llvmpipe instead runs a workgroup
// as one coroutine per SIMD vector of its width ("llvmpipe (LLVM 15.0.6, 256 bits)":
// 8 floats), and every coroutine carries its own private sums through the sample
// loop and into the reduction: one vector per workgroup measured 5x faster than 256
// threads there (full gradient of 16 default-material texels: 8.4 ms against 41 ms).
int defaultThreads(const std::string& renderer) {
  if (renderer.find("llvmpipe") == std::string::npos) return 256;
  const auto bits = renderer.find(" bits");
  int width = 256;
  if (bits != std::string::npos) {
    const auto begin = renderer.find_last_not_of("0123456789", bits - 1);
    width = std::atoi(renderer.substr(begin + 1, bits - begin - 1).c_str());
  }
  return std::clamp(width / 32, 4, 64);
}

void checkLayout(const ParameterLayout& L) {
  if (L.J < 1 || L.Np < 1 || L.Np > kMaxVariates)
    throw std::invalid_argument("GlGradientBackend: layout with J = " + std::to_string(L.J) +
                                ", Np = " + std::to_string(L.Np) +
                                "; J must be at least 1 and Np in 1.." +
                                std::to_string(kMaxVariates));
}

}  // namespace

GlGradientEngine::GlGradientEngine(GlContext& context, GlGradientLimits limits)
    : context_(context), limits_(limits) {
  queryLimits();
}

GlGradientEngine::GlGradientEngine(GlGradientLimits limits)
    : owned_(GlContext::createHeadless()), context_(*owned_), limits_(limits) {
  queryLimits();
}

void GlGradientEngine::queryLimits() {
  context_.makeCurrent();  // throws GpuError off the owner thread
  if (limits_.itemsPerDispatch < 1 || limits_.pageBytes < 1 || limits_.threadsPerItem < 0)
    throw std::invalid_argument("GlGradientBackend: limits must be positive");
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &maxBlockBytes_);
  glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &maxBufferTexels_);
  glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_COUNT, 0, &maxGroups_);
  GLint maxThreads = 0;
  glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_SIZE, 0, &maxThreads);
  checkGlError("GlGradientBackend: limits");
  threads_ =
      limits_.threadsPerItem > 0 ? limits_.threadsPerItem : defaultThreads(context_.renderer());
  if (threads_ > maxThreads)
    throw std::invalid_argument("GlGradientBackend: " + std::to_string(threads_) +
                                " threads per item, the driver allows " +
                                std::to_string(maxThreads));
}

// The members' destructors delete the GL names, which needs the context current on
// its owner thread: made current here, since another context may have been made
// current since (a nested fit's). Destroying the backend on another thread is a
// contract violation; the names are then leaked rather than deleted without a context.
GlGradientEngine::~GlGradientEngine() {
  if (context_.isOwner()) {
    try {
      context_.makeCurrent();
    } catch (const GpuError& e) {
      log::error(std::string("GlGradientBackend: ") + e.what());
    }
    return;
  }
  log::error("GlGradientBackend destroyed off its GL context's owner thread; its GL objects leak");
  struct Leaked {
    GlBuffer pairs;
    GlTexture pairsTexture;
    GlBuffer params, texels, result;
    std::vector<Page> pages;
    std::map<std::tuple<int, int, int>, Program> programs;
  };
  static_cast<void>(new Leaked{std::move(pairs_), std::move(pairsTexture_), std::move(params_),
                               std::move(texels_), std::move(result_), std::move(pages_),
                               std::move(programs_)});
}

void GlGradientEngine::bind(const Btf& btf) {
  context_.makeCurrent();  // throws GpuError off the owner thread
  const int K = btf.pairCount();
  const Sampling& S = btf.sampling();
  if (2 * std::int64_t(K) > maxBufferTexels_)
    throw GpuError("GlGradientBackend: " + std::to_string(K) +
                   " direction pairs exceed GL_MAX_TEXTURE_BUFFER_SIZE (" +
                   std::to_string(maxBufferTexels_) + " texels)");
  std::vector<GlPair> pairs(std::size_t(std::max(K, 1)), GlPair{{0, 0, 1}, 0, {0, 0, 1}, 0});
  for (int k = 0; k < K; ++k) {
    const auto& l = S.light(k).w;
    const auto& v = S.view(k).w;
    pairs[std::size_t(k)] = {{float(l.x()), float(l.y()), float(l.z())},
                             S.weight(k),
                             {float(v.x()), float(v.y()), float(v.z())},
                             0.0f};
  }
  pairs_ = createBuffer(GLsizeiptr(pairs.size() * sizeof(GlPair)), pairs.data(), GL_STATIC_DRAW);
  pairsTexture_ = createTexture(GL_TEXTURE_BUFFER);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, pairs_.get());

  // Pages of whole texels, each one buffer texture of at most pageBytes and
  // GL_MAX_TEXTURE_BUFFER_SIZE texels (the shader's int index t K + k stays below it).
  const std::size_t texelBytes = std::size_t(std::max(K, 1)) * Btf::kChannels * sizeof(float);
  const std::size_t perPage = std::min(limits_.pageBytes / texelBytes,
                                       std::size_t(maxBufferTexels_) / std::size_t(std::max(K, 1)));
  if (perPage < 1)
    throw GpuError("GlGradientBackend: one texel's data (" + std::to_string(texelBytes) +
                   " bytes) exceeds a page (" + std::to_string(limits_.pageBytes) +
                   " bytes, GL_MAX_TEXTURE_BUFFER_SIZE " + std::to_string(maxBufferTexels_) +
                   " texels)");
  texelsPerPage_ = int(std::min<std::size_t>(perPage, 1u << 30));
  pages_.clear();
  for (int first = 0; first < btf.texelCount(); first += texelsPerPage_) {
    Page p;
    p.first = first;
    p.count = std::min(texelsPerPage_, btf.texelCount() - first);
    p.rho = createBuffer(GLsizeiptr(std::size_t(p.count) * texelBytes),
                         K > 0 ? btf.abrdf(first) : nullptr, GL_STATIC_DRAW);
    p.rhoTexture = createTexture(GL_TEXTURE_BUFFER);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_RGB32F, p.rho.get());
    pages_.push_back(std::move(p));
  }
  pairCount_ = K;
  texelCount_ = btf.texelCount();
  checkGlError("GlGradientBackend::bind");
}

int GlGradientEngine::pageOf(int texel) const {
  if (texel < 0 || texel >= texelCount_)
    throw std::out_of_range("GlGradientBackend: texel " + std::to_string(texel) +
                            " is not in the bound BTF of " + std::to_string(texelCount_));
  return texel / texelsPerPage_;
}

const GlGradientEngine::Program& GlGradientEngine::program(const ParameterLayout& L, int kind) {
  const auto key = std::make_tuple(L.J, L.Np, kind);
  if (auto it = programs_.find(key); it != programs_.end()) return it->second;

  // The final reduction holds `chunk` components of every thread in shared memory
  // (reduce.glsl: chunk x (threads + 1) doubles).
  const int stride =
      kind == kMuSystemKind ? muSystemRow(L) : GradientRow(L, BlockMask{std::uint8_t(kind)}).stride;
  const int chunk =
      std::min(stride, context_.maxComputeSharedBytes() / int((threads_ + 1) * sizeof(double)));
  if (chunk < 1)
    throw GpuError("GlGradientBackend: " + std::to_string(context_.maxComputeSharedBytes()) +
                   " bytes of compute shared memory cannot hold one reduction row");

  const ParamRecord record(L);
  Defines defines = layoutDefines(L.J, L.Np);
  auto define = [&](const char* name, int value) {
    defines.emplace_back(name, std::to_string(value));
  };
  define("LOBE_THREADS", threads_);
  define("LOBE_REDUCE_CHUNK", chunk);
  define("LOBE_FLUSH_SAMPLES", kFlushSamples);
  define("LOBE_UNIT_PAIRS", kPairsUnit);
  define("LOBE_UNIT_RHO", kRhoUnit);
  define("LOBE_BINDING_PARAMS", kParams);
  define("LOBE_BINDING_TEXELS", kTexels);
  define("LOBE_BINDING_RESULT", kResult);
  define("LOBE_PARAM_MU", record.mu);
  define("LOBE_PARAM_CENTRE", record.centre);
  define("LOBE_PARAM_ALPHA", record.alpha);
  define("LOBE_PARAM_STRIDE", record.stride);
  std::string path;
  if (kind == kMuSystemKind) {
    path = "fit/mu_system.comp";
    define("LOBE_OUT_STRIDE", muSystemRow(L));
  } else {
    path = "fit/gradient.comp";
    const BlockMask m{std::uint8_t(kind)};
    const GradientRow row(L, m);
    define("LOBE_WANT_MU", m.has(Block::Mu));
    define("LOBE_WANT_XI", m.has(Block::Xi));
    define("LOBE_WANT_LAMBDA", m.has(Block::Lambda));
    define("LOBE_WANT_ALPHA", m.has(Block::Alpha));
    define("LOBE_OUT_MU", row.mu);
    define("LOBE_OUT_LAMBDA", row.lambda);
    define("LOBE_OUT_S", row.S);
    define("LOBE_OUT_ALPHA", row.alpha);
    define("LOBE_OUT_STRIDE", row.stride);
  }
  Program p;
  p.program = GlProgram::compute(path, defines);
  p.pairCount = p.program.uniform("pairCount");
  log::debug("GlGradientBackend: " + path + " for J = " + std::to_string(L.J) +
             ", Np = " + std::to_string(L.Np) + ", kind " + std::to_string(kind) +
             ", reduction chunk " + std::to_string(chunk));
  return programs_.emplace(key, std::move(p)).first->second;
}

int GlGradientEngine::dispatchSize(const ParameterLayout& L, int resultDoubles) const {
  // Each of the per-dispatch buffers is bound whole, so each must fit one SSBO block.
  const std::size_t paramBytes = std::size_t(ParamRecord(L).stride) * sizeof(GlCentre);
  const std::size_t resultBytes = std::size_t(resultDoubles) * sizeof(double);
  const std::size_t block = std::size_t(maxBlockBytes_);
  const std::size_t n = std::min({std::size_t(limits_.itemsPerDispatch), block / paramBytes,
                                  block / resultBytes, std::size_t(std::max(maxGroups_, 1))});
  return int(std::max<std::size_t>(n, 1));
}

void GlGradientEngine::growBuffer(GlBuffer& buffer, std::size_t& capacity, std::size_t bytes,
                                  GLenum usage) {
  if (buffer && bytes <= capacity) return;
  capacity = std::max(bytes, capacity + capacity / 2);
  buffer = createBuffer(GLsizeiptr(capacity), nullptr, usage);
}

void GlGradientEngine::run(const Program& prog, const ParameterLayout& L, const Batch& batch,
                           int rowDoubles, std::vector<double>& rows) {
  const int n = int(batch.x.size());
  const ParamRecord record(L);
  // Unpack as the model reads it: xiHat = xi / max(|xi|, kCentreNormMin), in double
  // before rounding, so the float centres are unit to the last bit.
  const std::size_t recordBytes = std::size_t(record.stride) * sizeof(GlCentre);
  packed_.assign(std::size_t(n) * recordBytes, std::byte{0});
  std::vector<std::int32_t> texels(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double* x = batch.x[std::size_t(i)];
    std::byte* r = packed_.data() + std::size_t(i) * recordBytes;
    auto put = [r](int entry, const auto& value) {  // one vec4 of the record
      static_assert(sizeof(value) == 16);
      std::memcpy(r + std::size_t(entry) * 16, &value, sizeof(value));
    };
    for (int j = 0; j < L.J; ++j)
      put(record.mu + j,
          GlMu{{float(x[L.mu(j, 0)]), float(x[L.mu(j, 1)]), float(x[L.mu(j, 2)])}, 0.0f});
    for (int j = 0; j < L.J; ++j)
      for (int v = 0; v < L.Np; ++v) {
        const double* xi = x + L.xi(j, v);
        const double norm = std::max(std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]),
                                     model::kCentreNormMin);
        put(record.centre + j * L.Np + v,
            GlCentre{{float(xi[0] / norm), float(xi[1] / norm), float(xi[2] / norm)},
                     float(x[L.lambda(j, v)])});
      }
    for (int v = 0; v < L.Np; ++v)
      put(record.alpha + v,
          GlAlpha{{float(x[L.alpha(v, 0)]), float(x[L.alpha(v, 1)])}, {0.0f, 0.0f}});
    texels[std::size_t(i)] = batch.texel[std::size_t(i)] - batch.page->first;
  }

  const std::size_t paramBytes = packed_.size();
  const std::size_t texelBytes = texels.size() * sizeof(std::int32_t);
  const std::size_t resultBytes = std::size_t(n) * std::size_t(rowDoubles) * sizeof(double);
  growBuffer(params_, paramsBytes_, paramBytes, GL_STREAM_DRAW);
  growBuffer(texels_, texelsBytes_, texelBytes, GL_STREAM_DRAW);
  growBuffer(result_, resultBytes_, resultBytes, GL_STREAM_READ);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, params_.get());
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(paramBytes), packed_.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, texels_.get());
  glBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(texelBytes), texels.data());

  glActiveTexture(GL_TEXTURE0 + kPairsUnit);
  glBindTexture(GL_TEXTURE_BUFFER, pairsTexture_.get());
  glActiveTexture(GL_TEXTURE0 + kRhoUnit);
  glBindTexture(GL_TEXTURE_BUFFER, batch.page->rhoTexture.get());
  glActiveTexture(GL_TEXTURE0);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kParams, params_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kTexels, texels_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kResult, result_.get());
  prog.program.use();
  glUniform1i(prog.pairCount, pairCount_);
  glDispatchCompute(GLuint(n), 1, 1);
  // The shader's writes must be visible to glGetBufferSubData.
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
  rows.resize(std::size_t(n) * std::size_t(rowDoubles));
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, result_.get());
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(resultBytes), rows.data());
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  checkGlError("GlGradientBackend dispatch");
}

void GlGradientEngine::evaluate(const ParameterLayout& L, std::span<const EvalItem> items,
                                BlockMask mask) {
  context_.makeCurrent();  // throws GpuError off the owner thread
  checkLayout(L);
  if (items.empty()) return;
  if (pairCount_ < 0) throw std::logic_error("GlGradientBackend::evaluate before bind");

  // Groups: [page][0 = value only, 1 = with gradient].
  std::vector<std::vector<std::size_t>> groups(pages_.size() * 2);
  for (std::size_t i = 0; i < items.size(); ++i) {
    const bool gradient = items[i].g != nullptr && mask.bits != 0;
    groups[std::size_t(pageOf(items[i].texel)) * 2 + (gradient ? 1 : 0)].push_back(i);
  }
  std::vector<double> rows;
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const std::vector<std::size_t>& group = groups[gi];
    if (group.empty()) continue;
    const BlockMask m = gi % 2 ? mask : BlockMask{};
    const GradientRow row(L, m);
    const Program& prog = program(L, m.bits);
    const std::size_t chunk = std::size_t(dispatchSize(L, row.stride));
    for (std::size_t begin = 0; begin < group.size(); begin += chunk) {
      const std::size_t end = std::min(group.size(), begin + chunk);
      Batch batch;
      batch.page = &pages_[gi / 2];
      for (std::size_t p = begin; p < end; ++p) {
        batch.x.push_back(items[group[p]].x);
        batch.texel.push_back(items[group[p]].texel);
      }
      run(prog, L, batch, row.stride, rows);

      for (std::size_t p = begin; p < end; ++p) {
        const EvalItem& item = items[group[p]];
        const double* r = rows.data() + (p - begin) * std::size_t(row.stride);
        *item.f = r[0];
        if (!(gi % 2)) continue;
        double* g = item.g;
        if (row.mu >= 0) std::copy(r + row.mu, r + row.mu + 3 * L.J, g + L.muOffset());
        if (row.lambda >= 0)
          std::copy(r + row.lambda, r + row.lambda + L.J * L.Np, g + L.lambdaOffset());
        if (row.alpha >= 0) std::copy(r + row.alpha, r + row.alpha + 2 * L.Np, g + L.alphaOffset());
        if (row.S < 0) continue;
        for (int jn = 0; jn < L.J * L.Np; ++jn) {
          // dE/dxi = lambda (I - xiHat xiHat^T) S / |xi|, S = sum dE/d(exponent) psi.
          const double* xi = item.x + L.xiOffset() + 3 * jn;
          const double norm = std::max(std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]),
                                       model::kCentreNormMin);
          const double xh[3] = {xi[0] / norm, xi[1] / norm, xi[2] / norm};
          const double* S = r + row.S + 3 * jn;
          const double dot = S[0] * xh[0] + S[1] * xh[1] + S[2] * xh[2];
          const double scale = item.x[L.lambdaOffset() + jn] / norm;
          for (int a = 0; a < 3; ++a) g[L.xiOffset() + 3 * jn + a] = scale * (S[a] - xh[a] * dot);
        }
      }
    }
  }
}

void GlGradientEngine::muSystems(const ParameterLayout& L, std::span<const MuSystemItem> items) {
  context_.makeCurrent();  // throws GpuError off the owner thread
  checkLayout(L);
  if (items.empty()) return;
  if (pairCount_ < 0) throw std::logic_error("GlGradientBackend::muSystems before bind");

  std::vector<std::vector<std::size_t>> groups(pages_.size());
  for (std::size_t i = 0; i < items.size(); ++i)
    groups[std::size_t(pageOf(items[i].texel))].push_back(i);
  const int stride = muSystemRow(L);
  const Program& prog = program(L, kMuSystemKind);
  const std::size_t chunk = std::size_t(dispatchSize(L, stride));
  std::vector<double> rows;
  const int J = L.J;
  for (std::size_t page = 0; page < groups.size(); ++page) {
    const std::vector<std::size_t>& group = groups[page];
    for (std::size_t begin = 0; begin < group.size(); begin += chunk) {
      const std::size_t end = std::min(group.size(), begin + chunk);
      Batch batch;
      batch.page = &pages_[page];
      for (std::size_t p = begin; p < end; ++p) {
        batch.x.push_back(items[group[p]].x);
        batch.texel.push_back(items[group[p]].texel);
      }
      run(prog, L, batch, stride, rows);
      for (std::size_t p = begin; p < end; ++p) {
        const MuSystemItem& item = items[group[p]];
        const double* r = rows.data() + (p - begin) * std::size_t(stride);
        for (int j = 0; j < J; ++j)
          for (int jj = j; jj < J; ++jj) {
            item.A[j * J + jj] = item.A[jj * J + j] = *r;
            ++r;
          }
        std::copy(r, r + 3 * J, item.B);
      }
    }
  }
}

// ---- GlGradientBackend: the GL-free face of the engine ----

GlGradientBackend::GlGradientBackend(GlContext& context, GlGradientLimits limits)
    : engine_(std::make_unique<GlGradientEngine>(context, limits)) {}
GlGradientBackend::GlGradientBackend(GlGradientLimits limits)
    : engine_(std::make_unique<GlGradientEngine>(limits)) {}
GlGradientBackend::~GlGradientBackend() = default;
void GlGradientBackend::bind(const Btf& btf) {
  engine_->bind(btf);
}
void GlGradientBackend::evaluate(const ParameterLayout& layout, std::span<const EvalItem> items,
                                 BlockMask gradientBlocks) {
  engine_->evaluate(layout, items, gradientBlocks);
}
void GlGradientBackend::muSystems(const ParameterLayout& layout,
                                  std::span<const MuSystemItem> items) {
  engine_->muSystems(layout, items);
}
const GlContext& GlGradientBackend::context() const {
  return engine_->context();
}
int GlGradientBackend::pageCount() const {
  return engine_->pageCount();
}
int GlGradientBackend::programCount() const {
  return engine_->programCount();
}
int GlGradientBackend::threadsPerItem() const {
  return engine_->threadsPerItem();
}

}  // namespace lobe::gpu
