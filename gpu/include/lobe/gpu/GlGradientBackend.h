#pragma once
// The OpenGL 4.3 compute GradientBackend (docs/FITTING.md): E_err of
// Eq. (10), its gradient and the mu normal equations for a whole batch of texels in
// one dispatch (shaders/fit/gradient.comp, shaders/fit/mu_system.comp), with the
// bound BTF resident in buffer textures; a call moves only parameters and results.
//
// Threads: a GL context has one owner thread. Every call, construction and
// destruction included, must come from that thread; calls check it (GlContext::
// makeCurrent, which also makes the context current again if another one was made
// current since) and throw GpuError otherwise. TexelFitter and HierarchicalFitter
// call their backend from the thread that runs the fit, never from TBB workers.

#include <cstddef>
#include <memory>
#include <span>
#include <string>

#include "lobe/fit/GradientBackend.h"
#include "lobe/gpu/GlContext.h"

namespace lobe::gpu {

// Bounds on what the backend keeps in GPU memory; the defaults suit fitting, tests
// lower them to exercise the splitting.
struct GlGradientLimits {
  // rho of one buffer texture ("page"); also capped by GL_MAX_TEXTURE_BUFFER_SIZE
  // texels. A Bonn UBO2003 texel is 6561 x 3 floats = 77 KiB, so 256 MiB holds 3400.
  std::size_t pageBytes = std::size_t(256) << 20;
  // Items per dispatch (larger batches are split); also capped so that one dispatch's
  // parameter and result buffers fit GL_MAX_SHADER_STORAGE_BLOCK_SIZE.
  int itemsPerDispatch = 4096;
  // Threads per item (workgroup size); 0 chooses by device (GlGradientBackend.cpp says
  // why llvmpipe gets one SIMD vector and a GPU 256).
  int threadsPerItem = 0;
};

class GlGradientEngine;

class GlGradientBackend final : public GradientBackend {
 public:
  // Runs on `context` (which must outlive the backend), on its owner thread.
  explicit GlGradientBackend(GlContext& context, GlGradientLimits limits = {});
  // Creates a headless context current on the calling thread, which becomes the
  // owner thread, and owns it. Throws GpuUnavailable where there is no GL 4.3 core.
  explicit GlGradientBackend(GlGradientLimits limits = {});
  ~GlGradientBackend() override;
  GlGradientBackend(const GlGradientBackend&) = delete;
  GlGradientBackend& operator=(const GlGradientBackend&) = delete;

  std::string name() const override { return "gl"; }
  // Uploads directions, weights and rho once; later calls move only parameters and
  // results. Texels are split into pages of at most GlGradientLimits::pageBytes.
  void bind(const Btf& btf) override;
  // Items are grouped by page (one dispatch per page and split), and value-only items
  // (g == nullptr or an empty mask) run a program that skips the gradient.
  void evaluate(const ParameterLayout& layout, std::span<const EvalItem> items,
                BlockMask gradientBlocks) override;
  void muSystems(const ParameterLayout& layout, std::span<const MuSystemItem> items) override;

  const GlContext& context() const;
  // The pages of the last bind, and the compiled programs (for tests).
  int pageCount() const;
  int programCount() const;
  int threadsPerItem() const;

 private:
  std::unique_ptr<GlGradientEngine> engine_;
};

}  // namespace lobe::gpu
