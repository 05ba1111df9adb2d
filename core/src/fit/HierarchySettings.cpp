#include "lobe/fit/HierarchicalFitter.h"

#include "lobe/util/Error.h"

namespace lobe {

nlohmann::json HierarchySettings::toJson() const {
  return {{"enabled", enabled},
          {"smooth", smoothness.beta},
          {"neighbour_radius", neighbourRadius},
          {"upsampling_radius", upsamplingRadius},
          {"max_passes", maxPasses},
          {"finest_passes", finestPasses},
          {"pass_tolerance", passTolerance},
          {"fine_rounds", fineEffort.rounds},
          {"fine_joint_iterations", fineEffort.jointIterations},
          {"fine_lm_iterations", fineEffort.lmIterations},
          {"fine_lbfgs_memory", fineLbfgsMemory},
          {"full_effort_texels", fullEffortTexels},
          {"band_texels", bandTexels},
          {"align_lobes", alignLobes},
          {"rescue_fraction", rescueFraction},
          {"polish_fraction", polishFraction},
          {"polish_iterations", polishIterations},
          {"polish_hessian_stride", polishHessianStride}};
}

HierarchySettings HierarchySettings::fromJson(const nlohmann::json& j) {
  HierarchySettings h;
  try {
    h.enabled = j.value("enabled", h.enabled);
    if (j.contains("smooth")) h.smoothness.beta = j.at("smooth").get<std::array<double, 5>>();
    h.neighbourRadius = j.value("neighbour_radius", h.neighbourRadius);
    h.upsamplingRadius = j.value("upsampling_radius", h.upsamplingRadius);
    h.maxPasses = j.value("max_passes", h.maxPasses);
    h.finestPasses = j.value("finest_passes", h.finestPasses);
    h.passTolerance = j.value("pass_tolerance", h.passTolerance);
    h.fineEffort.rounds = j.value("fine_rounds", h.fineEffort.rounds);
    h.fineEffort.jointIterations = j.value("fine_joint_iterations", h.fineEffort.jointIterations);
    h.fineEffort.lmIterations = j.value("fine_lm_iterations", h.fineEffort.lmIterations);
    h.fineLbfgsMemory = j.value("fine_lbfgs_memory", h.fineLbfgsMemory);
    h.fullEffortTexels = j.value("full_effort_texels", h.fullEffortTexels);
    h.bandTexels = j.value("band_texels", h.bandTexels);
    // Projects written before these settings existed were fitted without them.
    h.alignLobes = j.value("align_lobes", false);
    h.rescueFraction = j.value("rescue_fraction", 0.0);
    h.polishFraction = j.value("polish_fraction", 0.0);
    h.polishIterations = j.value("polish_iterations", h.polishIterations);
    h.polishHessianStride = j.value("polish_hessian_stride", 1);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("hierarchy settings: ") + e.what());
  }
  h.validate();
  return h;
}

void HierarchySettings::validate() const {
  for (double b : smoothness.beta)
    if (!std::isfinite(b) || b < 0) throw InputError("--smooth: every beta must be >= 0");
  if (neighbourRadius < 1 || neighbourRadius > 4)
    throw InputError("the neighbour radius must be in 1..4");
  if (upsamplingRadius < 0 || upsamplingRadius > 4)
    throw InputError("the upsampling radius must be in 0..4");
  if (maxPasses < 1 || maxPasses > 100) throw InputError("--passes must be in 1..100");
  if (finestPasses < 0 || finestPasses > 100) throw InputError("--finest-passes must be in 0..100");
  if (bandTexels < 1) throw InputError("the band size must be at least one texel");
  if (!(rescueFraction >= 0.0 && rescueFraction <= 1.0))
    throw InputError("--rescue must be a fraction in [0, 1]");
  if (!(polishFraction >= 0.0 && polishFraction <= 1.0))
    throw InputError("--polish must be a fraction in [0, 1]");
  if (polishIterations < 1 || polishIterations > 1000)
    throw InputError("--polish-iterations must be in 1..1000");
  if (polishHessianStride < 1 || polishHessianStride > 1024)
    throw InputError("--polish-stride must be in 1..1024");
}

}  // namespace lobe
