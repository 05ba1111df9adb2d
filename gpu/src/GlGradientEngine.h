#pragma once
// The state and GL objects behind GlGradientBackend (lobe/gpu/GlGradientBackend.h),
// private to gpu/src so that the public header carries no GL type.

#include <cstddef>
#include <map>
#include <memory>
#include <span>
#include <tuple>
#include <vector>

#include "GlObjects.h"
#include "GlProgram.h"
#include "lobe/fit/GradientBackend.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/GlGradientBackend.h"

namespace lobe::gpu {

class GlGradientEngine {
 public:
  // Runs on `context` (which must outlive the backend), on its owner thread.
  GlGradientEngine(GlContext& context, GlGradientLimits limits);
  // Creates a headless context current on the calling thread, which becomes the
  // owner thread, and owns it. Throws GpuUnavailable where there is no GL 4.3 core.
  explicit GlGradientEngine(GlGradientLimits limits);
  ~GlGradientEngine();
  GlGradientEngine(const GlGradientEngine&) = delete;
  GlGradientEngine& operator=(const GlGradientEngine&) = delete;

  // Uploads directions, weights and rho once; later calls move only parameters and
  // results. Texels are split into pages of at most GlGradientLimits::pageBytes.
  void bind(const Btf& btf);
  // Items are grouped by page (one dispatch per page and split), and value-only items
  // (g == nullptr or an empty mask) run a program that skips the gradient.
  void evaluate(const ParameterLayout& layout, std::span<const EvalItem> items,
                BlockMask gradientBlocks);
  void muSystems(const ParameterLayout& layout, std::span<const MuSystemItem> items);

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
