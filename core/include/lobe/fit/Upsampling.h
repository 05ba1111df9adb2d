#pragma once
// Upsampling by joint least squares, Eq. (13)-(14) (docs/MODEL.md, section 5): the
// initial parameters of a texel at level i are a blend of the fitted
// parameters of the level i-1 texels around its parent, with the blend
// weights that best reproduce its data from theirs:
//
//   w = argmin || B_i(t) - sum_t' w_t' B_{i-1}(t') ||^2  over all samples and channels   (13)
//   params_i(t) = sum_t' w_t' params_{i-1}(t'),  centres renormalised, clamped to bounds  (14)
//
// The window N_{i-1}(t) is the (2r+1)^2 parent-level texels around the parent
// (x/2, y/2), cut at the edges. Lobe order is inherited from the parents, so
// it stays consistent across texels (Eq. 16-19 compare lobe j with lobe j).

#include <functional>
#include <vector>

#include "lobe/model/ParameterLayout.h"

namespace lobe {

struct UpsamplingWindow {
  std::vector<int> parents;     // parent-level texel indices y W + x
  std::vector<double> weights;  // w_t', same length
};

// The parent-level texels of child (x, y)'s window, radius r (r = 1: 3x3).
std::vector<int> parentWindow(int x, int y, int parentWidth, int parentHeight, int radius);
// Where the parent (x/2, y/2) itself sits in parentWindow(x, y, ...): the
// `centre` that upsamplingWeights falls back on.
int parentWindowCentre(int x, int y, int parentWidth, int parentHeight, int radius);

// Eq. (13) for one child: weights over `parents` minimising the weighted
// squared difference (quadrature weights w_k per pair, all three channels).
// `child` and each `parentData[i]` are K x 3 floats (Btf::abrdf layout); a
// ridge of 1e-9 of the Gram matrix's mean diagonal keeps collinear parents
// (flat regions) solvable; if the child is black or the system is degenerate
// the weights fall back to 1 on the central parent (parents[centre]).
// K is pairWeights.size(), which must then not be empty.
std::vector<double> upsamplingWeights(const float* child,
                                      const std::vector<const float*>& parentData,
                                      const std::vector<float>& pairWeights, int centre);
// The same with K = pairCount given, so that an empty pairWeights can mean
// w_k = 1 for every pair.
std::vector<double> upsamplingWeights(const float* child,
                                      const std::vector<const float*>& parentData, int pairCount,
                                      const std::vector<float>& pairWeights, int centre);

// Eq. (14): the blended parameters, centres renormalised, every number clamped
// to [lower, upper] (layout.size() numbers each; a null bound is no bound).
// Lobe j of the result is the blend of lobe j of every parent: the plain
// weighted sum keeps the parents' lobe order, which Eq. (16)-(19) rely on. A
// centre whose blend collapses to ~0 takes the centre of the parent with the
// largest |weight|.
void blendParameters(const ParameterLayout& layout, const std::vector<const double*>& parentParams,
                     const std::vector<double>& weights, const double* lower, const double* upper,
                     double* out);

}  // namespace lobe
