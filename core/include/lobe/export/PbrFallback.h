#pragma once
// The standard material an export falls back to where the SRBF extension is not
// read: glTF 2.0's metallic-roughness BRDF (the specification's Appendix B) with
// base colour, metallic, roughness and a tangent-space normal fitted per texel of
// the finest exported level, to the measured BTF where the export has it, else to
// the full model's reconstruction (docs/EXPORT.md, "The PBR fallback").

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lobe/export/ExportModel.h"

namespace lobe::exports {

// One texel's fitted parameters, as the 8-bit textures store them.
struct PbrTexel {
  float baseColour[3] = {0.5f, 0.5f, 0.5f};  // linear
  float metallic = 0.0f, roughness = 0.5f;
  float normal[3] = {0.0f, 0.0f, 1.0f};  // tangent frame, unit
};

struct PbrFallback {
  int width = 0, height = 0;
  std::vector<PbrTexel> texels;  // row-major, row 0 = v 0
  // The SE ratio (docs/MODEL.md "Metrics", percent) of the quantised fallback over
  // every pair of the sampling, against `reference` ("input" or "model").
  double seRatioPercent = 0.0;
  std::string reference;
};

// The pairs of a sampling the per-texel search sums over: about 800 for the grid
// searches, every pair for the last step.
struct PbrSearchPairs {
  struct Pairs {
    std::vector<Eigen::Vector3d> l, v;
    std::vector<double> w;
    std::vector<int> k;  // the pair's index in the sampling
  };
  Pairs subset, all;
  explicit PbrSearchPairs(const Sampling& sampling);
};

// One texel's fallback fitted to y (K x 3, the sampling's pairs in order), as the
// textures store it (quantised).
PbrTexel fitPbrTexel(const PbrSearchPairs& pairs, const Eigen::MatrixXd& y);

// Fits the fallback on the finest level of `full` (the unpruned export).
PbrFallback fitPbrFallback(const ExportModel& full, const RefitTargets& targets);

// rho of the glTF BRDF times the cosine for one texel at the directions (l, v):
// the function the fit and the SE ratio use, in RGB.
void pbrReflectance(const PbrTexel& p, const Eigen::Vector3d& l, const Eigen::Vector3d& v,
                    double rgb[3]);

// A texture-space slice of the fallback at one (l, v) pair: texel (x, y) of the
// finest level at pixel (x, y), RGB floats row-major (`lobe render --mode fallback`).
std::vector<float> fallbackSlice(const PbrFallback& f, const Eigen::Vector3d& l,
                                 const Eigen::Vector3d& v);

// The three PNG textures of the fallback under dir/textures (base colour in sRGB,
// metallic-roughness with roughness in G and metallic in B, the normal map with +Y up
// the image), listed in `files`; returns their paths relative to dir in that order.
std::vector<std::string> writePbrTextures(const PbrFallback& f, const std::filesystem::path& dir,
                                          std::vector<std::string>& files);

}  // namespace lobe::exports
