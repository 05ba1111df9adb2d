#pragma once
// The measured data an export refits against and measures its SE ratios on.

#include <memory>
#include <string>
#include <vector>

#include "lobe/btf/Sampling.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/export/ExportModel.h"
#include "lobe/export/Exporter.h"

namespace lobe::exports {

// The measured pyramid of the project's input, aligned with the full model's mips,
// or empty (with a warning) when there is none that matches.
struct InputPyramid {
  std::unique_ptr<Pyramid> pyramid;
  Sampling sampling = Sampling::ubo2003();
  std::vector<const TexelStore*> levels;
  std::string spec;
};

// The input is options.input, else the project's own input reference; "none" or an empty
// reference gives none. A mismatch, or an input that cannot be opened, is a warning, unless
// options.input named it, which makes an unreadable one an InputError.
InputPyramid openInputPyramid(const Project& project, const ExportOptions& options,
                              const ExportModel& full, std::vector<std::string>& warnings);

}  // namespace lobe::exports
