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
#include <map>
#include <memory>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "lobe/fit/GradientBackend.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/GlObjects.h"
#include "lobe/gpu/GlProgram.h"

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

  const GlContext& context() const { return context_; }
  // The pages of the last bind, and the compiled programs (for tests).
  int pageCount() const { return int(pages_.size()); }
  int programCount() const { return int(programs_.size()); }
  int threadsPerItem() const { return threads_; }

 private:
  struct Program {
    GlProgram program;
    GLint pairCount = -1;
  };
  struct Page {
    GlBuffer rho;
    GlTexture rhoTexture;
    int first = 0, count = 0;
  };
  // A dispatch-sized set of items of one page: its parameter vectors and texels.
  struct Batch {
    const Page* page = nullptr;
    std::vector<const double*> x;
    std::vector<int> texel;
  };

  void queryLimits();
  const Program& program(const ParameterLayout& layout, int kind);
  int pageOf(int texel) const;
  // Items per dispatch for rows of `resultDoubles` doubles.
  int dispatchSize(const ParameterLayout& layout, int resultDoubles) const;
  // Packs, uploads, dispatches one workgroup per item and reads back
  // batch.x.size() rows of `rowDoubles` doubles.
  void run(const Program& program, const ParameterLayout& layout, const Batch& batch,
           int rowDoubles, std::vector<double>& rows);
  void growBuffer(GlBuffer& buffer, std::size_t& capacity, std::size_t bytes, GLenum usage);

  std::unique_ptr<GlContext> owned_;  // declared first: destroyed after every GL object
  GlContext& context_;
  GlGradientLimits limits_;
  GLint64 maxBlockBytes_ = 0;  // GL_MAX_SHADER_STORAGE_BLOCK_SIZE
  GLint maxBufferTexels_ = 0;  // GL_MAX_TEXTURE_BUFFER_SIZE
  GLint maxGroups_ = 0;        // GL_MAX_COMPUTE_WORK_GROUP_COUNT in x
  int threads_ = 0;            // per workgroup

  int pairCount_ = -1;  // K of the bound BTF; -1 before bind
  int texelCount_ = 0;
  int texelsPerPage_ = 1;
  GlBuffer pairs_;
  GlTexture pairsTexture_;
  std::vector<Page> pages_;

  GlBuffer params_, texels_, result_;
  std::size_t paramsBytes_ = 0, texelsBytes_ = 0, resultBytes_ = 0;
  std::vector<std::byte> packed_;                          // the item records of one dispatch
  std::map<std::tuple<int, int, int>, Program> programs_;  // (J, Np, kind)
};

}  // namespace lobe::gpu
