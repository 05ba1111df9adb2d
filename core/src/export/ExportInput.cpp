#include "ExportInput.h"

#include "lobe/io/Input.h"
#include "lobe/project/Project.h"
#include "lobe/util/Error.h"

namespace lobe::exports {

InputPyramid openInputPyramid(const Project& project, const ExportOptions& options,
                              const ExportModel& full, std::vector<std::string>& warnings) {
  InputPyramid p;
  p.spec = options.input.empty() ? project.input : options.input;
  if (p.spec == "none" || p.spec.empty()) return p;
  try {
    const auto source = io::openInput(p.spec);
    TexelStore finest = io::inputStore(*source);
    p.sampling = finest.sampling();
    if (finest.width() != project.width || finest.height() != project.height) {
      warnings.push_back(p.spec + ": " + std::to_string(finest.width()) + "x" +
                         std::to_string(finest.height()) + " texels, the project " +
                         std::to_string(project.width) + "x" + std::to_string(project.height) +
                         ": refitting against the model");
      return p;
    }
    p.pyramid = std::make_unique<Pyramid>(Pyramid::build(TexelStore::open(finest.path())));
    for (const ExportLevel& l : full.levels) {
      if (l.pyramidLevel >= p.pyramid->levelCount()) break;
      const TexelStore& s = p.pyramid->level(l.pyramidLevel);
      if (s.width() != l.width || s.height() != l.height) break;
      p.levels.push_back(&s);
    }
    if (p.levels.size() != full.levels.size()) {
      warnings.push_back(p.spec +
                         ": its pyramid does not match the project's levels: refitting "
                         "against the model");
      p.levels.clear();
    }
  } catch (const InputError& e) {
    if (!options.input.empty()) throw;  // asked for explicitly: an error
    warnings.push_back(std::string(e.what()) + ": refitting against the model");
    p.sampling = Sampling::ubo2003();
  }
  return p;
}

}  // namespace lobe::exports
