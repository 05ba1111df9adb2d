#pragma once
// What an export holds (docs/EXPORT.md): the SRBF model of Eq. (8)/(11) with a
// possibly reduced layout (J lobes, Np variates), each of its per-texel numbers
// either read from a texture-array slot or compiled into the shader as a constant,
// and the kept pyramid levels as mips (section 6.3), finest first. The full export
// stores every number; pruneModel leaves out what a scene profile does not need.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "lobe/btf/Sampling.h"
#include "lobe/export/SceneProfile.h"
#include "lobe/model/ParameterLayout.h"

namespace lobe {
struct Project;
class TexelStore;
}  // namespace lobe

namespace lobe::exports {

// Section 6.3's texture arrays, one per parameter category.
enum class Category : int { Coefficients = 0, Centres = 1, Alphas = 2 };
inline constexpr int kCategoryCount = 3;
const char* toString(Category c);  // "coefficients", "centres", "alphas"

// One stored scalar per texel: channel `channel` (0..3 = RGBA) of layer `layer`.
struct Slot {
  Category category = Category::Coefficients;
  int layer = 0, channel = 0;
  std::string name;  // what it holds, e.g. "lobe3.centre1.X", "lobe0.mu.Y" (grey)
};

// Where parameter i of the layout comes from: a slot, or a constant.
struct ParameterSource {
  int slot = -1;  // < 0: the constant `value`
  double value = 0.0;
};

// One kept level: texel-major, layout.size() numbers per texel, centres unit,
// every number as stored (slots rounded to the export's precision).
struct ExportLevel {
  int width = 0, height = 0;
  int pyramidLevel = 0;  // section 5 numbering: 0 is the coarsest
  std::vector<double> params;
};

struct ExportModel {
  ParameterLayout layout;               // after pruning
  std::vector<int> lobeOrigin;          // the project's index of each kept lobe
  std::vector<ParameterSource> source;  // layout.size() entries
  std::vector<Slot> slots;
  int firstMip = 0;                 // mips of the project's chain left out at the fine end
  std::vector<ExportLevel> levels;  // finest kept first
  Precision precision = Precision::Half;

  int layers(Category c) const;  // ceil(slots of c / 4)
  // Bytes of the texture data: slots x texels over the kept levels x 2 (half) or 4.
  std::size_t textureBytes() const;
  // "lobe3.centre1.X"-style name of parameter i of the layout.
  std::string parameterName(int i) const;
};

// The project's levels as GL's mip chain (finest first, levels that leave the
// floor(size / 2) chain dropped, as gpu/ParameterMips does), quantised to half like
// project/Project.h quantiseToHalf.
std::vector<ExportLevel> projectMips(const Project& project);

// Every number in a slot: the unpruned export.
ExportModel fullModel(const ParameterLayout& layout, std::vector<ExportLevel> mips,
                      Precision precision = Precision::Half);

// prod_n G(psi_n . xi_jn | lambda_jn) of Eq. (4), with psi of Eq. (12), for every
// pair k of `sampling` and lobe j: a K x J matrix. rho^ = G mu (Eq. 8).
Eigen::MatrixXd lobeValues(const ParameterLayout& layout, const double* x,
                           const Sampling& sampling);

// The exact linear least-squares mu of Eq. (10) with the other blocks of x fixed:
// the mu normal equations (G^T W G) mu_c = G^T W y_c per channel (section 6.2:
// "the mu block is linear least squares"). y is K x 3 (Btf::abrdf order).
Eigen::MatrixXd refitMu(const Eigen::MatrixXd& G, const Sampling& sampling, const float* y);

// What pruning left out and what it cost.
struct PruneReport {
  std::vector<int> droppedLobes;          // project indices
  std::vector<double> lobeContribution;   // per project lobe: max over texels, percent
  std::vector<std::string> constantMaps;  // parameter names turned into constants
  std::vector<std::string> greyLobes;     // "lobe2" : mu stored once
  std::vector<std::pair<int, std::string>> foldedAlphas;  // variate, "halfway"/"light"/"view"
  std::vector<int> droppedMips;                           // mip indices of the project's chain
  double toleranceScale = 0.0;                            // s of the back-off (docs/EXPORT.md)
  double seVsFullPercent = 0.0;  // max over kept levels, against the full export
  bool refitAgainstInput = false;
};

// Refit targets: the measured pyramid (one store per kept mip, finest first, sizes
// matching) or none (the full model's reconstruction is the target).
struct RefitTargets {
  Sampling sampling;                     // the pairs E_err sums over
  std::vector<const TexelStore*> input;  // empty: the full model's reconstruction
};

// Leaves out what `profile` does not need (docs/EXPORT.md gives the order and the
// back-off that keeps the budget). `full` comes from fullModel. Throws InputError
// naming profile.path and max_texel_density when the density needs a mip past the
// pyramid.
ExportModel pruneModel(const ExportModel& full, const SceneProfile& profile,
                       const RefitTargets& targets, PruneReport& report);

// rho^ sums of a model against the full export on one kept level (the same level
// of both), and against a measured level: for the report.
struct LevelErrors {
  double seVsFullPercent = 0.0;
  double seFullVsInputPercent = -1.0, seVsInputPercent = -1.0;  // < 0: no input
};
LevelErrors levelErrors(const ExportModel& model, const ExportModel& full, int level,
                        const RefitTargets& targets);

}  // namespace lobe::exports
