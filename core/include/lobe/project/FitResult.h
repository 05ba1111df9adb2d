#pragma once
// What a finished hierarchical fit becomes: the Project (every level's
// parameters, the settings) with its fit report (docs/CLI.md, "Report JSON").
// Shared by `lobe fit` and lobe-studio's fit panel, so the two write the same
// project and the same report keys.

#include <nlohmann/json.hpp>
#include <string>

#include "lobe/fit/FitSettings.h"
#include "lobe/fit/GradientBackend.h"
#include "lobe/fit/HierarchicalFitter.h"
#include "lobe/project/Project.h"

namespace lobe {

// What the report says about the run beyond the fitter's state.
struct FitRunInfo {
  std::string input;  // as given to the fit (a path, @default, @MATERIAL[:SIZE])
  FitSettings settings;
  HierarchySettings hierarchy;
  nlohmann::json trace = nlohmann::json::array();  // {"t", "se_ratio_percent", "level", ...}
  double secondsBefore = 0.0;  // fitting time of earlier rounds (the CLI's J growth)
  std::string glRenderer;      // GL_RENDERER when the GL backend ran; empty otherwise
  int threads = 0;
};

// The report's "levels": one object per finished level.
nlohmann::json levelsReport(const HierarchyState& state);

// The project of a fit that reached the finest level (state.params has one
// vector per level of `fitter`), with its report: the errors are measured on
// the parameters as stored (storeAsHalf) through `backend`. The report has
// every key of docs/CLI.md that the fit itself knows; callers add theirs
// ("stopped", "target_met", "model_selection").
Project assembleProject(const HierarchicalFitter& fitter, const HierarchyState& state,
                        const FitRunInfo& run, GradientBackend& backend, double inputMax);

}  // namespace lobe
