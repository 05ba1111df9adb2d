#pragma once
// The project file that `lobe fit` writes: the input reference, the settings,
// the fitted parameters and the fit report. Saved atomically (temporary file,
// then rename) and versioned, so a crash mid-save never corrupts a project.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lobe/fit/FitSettings.h"

namespace lobe {

class Btf;

// One fitted pyramid level (section 5): coarsest first in Project::levels.
struct ProjectLevel {
  int width = 0, height = 0;
  std::vector<double> params;  // texel-major, layout().size() per texel
};

struct Project {
  // 2: the binary container (project/Container.h) with every level; version 1
  // (one JSON document, one level) is still read.
  static constexpr int kVersion = 2;
  std::string input;  // as given to `lobe fit` (a path, or @default / @MATERIAL[:SIZE])
  FitSettings settings;
  nlohmann::json hierarchy = nlohmann::json::object();  // the hierarchy settings used
  int width = 0, height = 0;                            // the finest level
  std::vector<double> params;        // the finest level: texel-major, layout().size() per texel
  std::vector<ProjectLevel> levels;  // coarser levels, coarsest first (empty: single level)
  nlohmann::json report;             // the report of the fit that produced it
  nlohmann::json history = nlohmann::json::array();  // edits (the GUI's undo history)
  // lobe-studio's results and view (docs/FORMATS.md, "studio"): the fit chart's
  // trace and the view state. Empty in what `lobe fit` and older versions write.
  nlohmann::json studio = nlohmann::json::object();
  // E_err (Eq. 10) per finest-level texel of the parameters as the last fit kept
  // them (project/StoredParameters.h); empty: none.
  std::vector<double> errorMap;
};

void saveProject(const std::string& path, const Project& project);  // throws WorkError
Project loadProject(const std::string& path);                       // throws InputError

// Parameters as stored: centres normalised and every number rounded to half
// float (the paper's storage, section 7.1), so errors are measured on what is kept.
std::vector<double> quantiseToHalf(const ParameterLayout& layout,
                                   const std::vector<double>& params);

// rho^ of Eq. (8)/(11) for every texel and pair of `like`.
Btf reconstruct(const Btf& like, const ParameterLayout& layout, const std::vector<double>& params);

}  // namespace lobe
