#include "lobe/project/FitResult.h"

#include "lobe/metrics/Metrics.h"
#include "lobe/project/StoredParameters.h"
#include "lobe/util/Error.h"

namespace lobe {

using nlohmann::json;

json levelsReport(const HierarchyState& state) {
  json levels = json::array();
  for (const LevelStats& l : state.stats)
    levels.push_back({{"level", l.level},
                      {"width", l.width},
                      {"height", l.height},
                      {"se_ratio_percent", l.seRatioPercent},
                      {"seconds", l.seconds},
                      {"passes", l.passes}});
  return levels;
}

Project assembleProject(const HierarchicalFitter& fitter, const HierarchyState& state,
                        const FitRunInfo& run, GradientBackend& backend, double inputMax) {
  const int levels = fitter.levelCount();
  if (state.params.size() != std::size_t(levels))
    throw WorkError(run.input + ": the fit stopped at level " + std::to_string(state.level + 1) +
                    " of " + std::to_string(levels) + "; there is no finest level to save");
  const FitSettings& s = run.settings;
  const HierarchySettings& h = run.hierarchy;
  const TexelStore& top = fitter.store(levels - 1);
  Project project;
  project.input = run.input;
  project.settings = s;
  project.hierarchy = h.toJson();
  project.width = top.width();
  project.height = top.height();
  // Every level as kept: half floats, mu solved again for the rounded lobes
  // (project/StoredParameters.h).
  for (std::size_t i = 0; i + 1 < state.params.size(); ++i) {
    const TexelStore& st = fitter.store(int(i));
    project.levels.push_back(
        {st.width(), st.height(),
         storeAsHalf(st, s, state.params[i], backend, inputMax, h.bandTexels).params});
  }
  StoredParameters finest =
      storeAsHalf(top, s, state.params.back(), backend, inputMax, h.bandTexels);
  project.params = std::move(finest.params);
  // E_err per finest texel (Eq. 10) of what is kept: lobe-studio's error map.
  project.errorMap = std::move(finest.errors);
  const ParameterLayout L = s.layout();
  // The SE ratio (docs/MODEL.md, Metrics) of what is kept.
  const metrics::ErrorSums& sums = finest.sums;
  const std::size_t bytesParams = metrics::parameterBytes(top.texelCount(), L.J, L.Np);
  const std::size_t bytesRaw = top.dataBytes();
  json report;
  report["se_ratio_percent"] = metrics::seRatioPercent(sums);
  report["psnr_db"] = metrics::psnrDb(sums);
  report["bytes_params"] = bytesParams;
  report["bytes_raw"] = bytesRaw;
  report["compression_ratio"] = metrics::compressionRatio(bytesRaw, bytesParams);
  report["fit_seconds"] = run.secondsBefore + state.seconds;
  report["lobes"] = s.lobes;
  report["variates"] = s.variates;
  report["parameterization"] = toString(s.parameterization);
  report["hierarchy"] = h.enabled;
  report["smooth"] = h.smoothness.beta;
  report["levels"] = levelsReport(state);
  report["trace"] = run.trace;
  report["backend"] = backend.name();
  if (!run.glRenderer.empty()) report["gl_renderer"] = run.glRenderer;
  report["threads"] = run.threads;
  report["seed"] = s.seed;
  report["version"] = LOBE_VERSION;
  report["abnormal_terminations"] = state.abnormal;
  project.report = report;
  return project;
}

}  // namespace lobe
