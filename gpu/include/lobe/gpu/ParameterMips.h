#pragma once
// The fitted pyramid levels of a project as the mip chain of the parameter
// textures (section 6.3: "the hierarchy levels are the mip levels"), finest
// first, with every number as stored: centres normalised and rounded to half
// (project/Project.h quantiseToHalf). Plain CPU data, shared by the GL upload
// (ParameterTextures) and its CPU twin (SliceReference), so both see the same
// levels and the same numbers.
//
// GL sizes mip m as max(1, floor(size_{m-1} / 2)); the pyramid of section 5
// rounds odd sizes up (TexelStore.h: "an odd edge averages what exists"). From
// the first pyramid level whose size leaves GL's chain on, the coarser levels
// cannot be mips: they are dropped here (and GL_TEXTURE_MAX_LEVEL ends the chain
// before them). A 2^n x 2^n sample keeps every level.

#include <vector>

#include "lobe/model/ParameterLayout.h"

namespace lobe {
struct Project;
}

namespace lobe::gpu {

struct ParameterMip {
  int width = 0, height = 0;
  std::vector<double> params;  // texel-major, layout.size() per texel, quantised
};

class ParameterMips {
 public:
  // The finest level and every coarser level that fits GL's chain.
  static ParameterMips fromProject(const Project& project);
  // From levels given finest first (tests, benchmarks); quantises them and drops
  // the levels that leave the chain, like fromProject.
  ParameterMips(const ParameterLayout& layout, std::vector<ParameterMip> finestFirst);

  const ParameterLayout& layout() const { return layout_; }
  int count() const { return int(mips_.size()); }
  const ParameterMip& mip(int m) const { return mips_[std::size_t(m)]; }
  const double* texel(int m, int x, int y) const {
    const ParameterMip& p = mip(m);
    return p.params.data() +
           (std::size_t(y) * std::size_t(p.width) + std::size_t(x)) * std::size_t(layout_.size());
  }
  // Pyramid levels the input had (section 5 numbering: 0 is the coarsest).
  int pyramidLevels() const { return pyramidLevels_; }
  // The mip that holds pyramid level `level`, or -1 if it left GL's chain.
  int mipOfLevel(int level) const;

 private:
  ParameterLayout layout_;
  std::vector<ParameterMip> mips_;
  int pyramidLevels_ = 0;
};

}  // namespace lobe::gpu
