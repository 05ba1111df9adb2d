#include "lobe/job/FitJob.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>

#include "lobe/btf/TexelStore.h"
#include "lobe/fit/LobeCorrespondence.h"
#include "lobe/project/Checkpoint.h"
#include "lobe/project/FitResult.h"
#include "lobe/util/Error.h"
#include "lobe/util/Log.h"

namespace lobe {
namespace {

using nlohmann::json;

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string format(const char* f, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

json selectionReport(const ModelChoice& choice, double targetSe) {
  json trials = json::array();
  for (const SelectionTrial& t : choice.trials)
    trials.push_back({{"lobes", t.lobes},
                      {"variates", t.variates},
                      {"parameterization", toString(t.parameterization)},
                      {"se_ratio_percent", t.seRatioPercent},
                      {"seconds", t.seconds},
                      {"meets", t.meets}});
  return {{"target_se_percent", targetSe},
          {"trials_met_target", choice.meetsTarget},
          {"lobes", choice.settings.lobes},
          {"variates", choice.settings.variates},
          {"parameterization", toString(choice.settings.parameterization)},
          {"projected_se_ratio_percent", choice.projectedSeRatioPercent},
          {"trials", trials}};
}

}  // namespace

FitJob::FitJob(const Pyramid& pyramid, double inputMax, BackendFactory backend, FitJobSpec spec)
    : pyramid_(pyramid),
      inputMax_(inputMax),
      factory_(std::move(backend)),
      spec_(std::move(spec)),
      from_(spec_.from) {}

FitJob::~FitJob() = default;

void FitJob::changeHierarchy(const HierarchySettings& changed) {
  const int radius = spec_.hierarchy.neighbourRadius, up = spec_.hierarchy.upsamplingRadius;
  spec_.hierarchy = changed;
  spec_.hierarchy.neighbourRadius = radius;
  spec_.hierarchy.upsamplingRadius = up;
}

void FitJob::releaseBackend() {
  backend_ = {};
}

// A checkpoint only continues the same fit of the same data.
json FitJob::identity() const {
  const FitSettings& s = spec_.settings;
  const json settings = {
      {"lobes", s.lobes},
      {"variates", s.variates},
      {"parameterization", toString(s.parameterization)},
      {"seed", s.seed},
      {"mu", s.muSolve == MuSolve::Exact ? "exact" : "lbfgsb"},
      {"growth", s.growth == LobeGrowth::AllAtOnce ? "all" : "incremental"},
      {"rounds", s.maxRounds},
      {"joint_iterations", s.jointIterations},
      {"lm_iterations", s.lmIterations},
      {"replace_passes", s.replacementPasses},
      {"lambda_min", s.lambdaMin},
      {"editable", s.editable},
      {"lambda_max", s.lambdaMax},
      {"init", s.initialGuess == InitialGuessMethod::Paper ? "paper" : "greedy"}};
  return {{"input_signature", hex64(spec_.inputSignature)},
          {"settings", settings},
          {"hierarchy", spec_.hierarchy.toJson()},
          {"from", from_},
          {"version", LOBE_VERSION}};
}

FitJobResult FitJob::run(const FitJobEvents& events) {
  if (!backend_.backend) backend_ = factory_();
  for (;;) {
    FitJobResult r = fitRound(events);
    if (!r.project) return r;
    const FitSettings& s = spec_.settings;
    const bool targetMet = spec_.targetSe <= 0 || r.report["target_met"].get<bool>();
    if (r.end == FitJobEnd::TimeLimit) return r;
    // Section 7.1, "increase J if the error is large": the next round starts every
    // level from this one's lobes (appendGreedyLobe) and fits again.
    if (growing_ && !targetMet && s.lobes < spec_.limits.maxLobes && spec_.hierarchy.enabled) {
      const int next =
          std::min(spec_.limits.maxLobes, std::max(s.lobes + 1, (s.lobes * 3 + 1) / 2));
      if (events.say)
        events.say(format("SE %.4f%% misses the target of %g%% with J = %d: growing to J = %d",
                          r.report["se_ratio_percent"].get<double>(), spec_.targetSe, s.lobes,
                          next));
      secondsBefore_ += r.state.seconds;
      rounds_.push_back({{"lobes", s.lobes},
                         {"se_ratio_percent", r.report["se_ratio_percent"]},
                         {"seconds", r.state.seconds}});
      seed_ = std::move(r.project);
      from_ = spec_.output;
      spec_.settings.lobes = next;
      spec_.resume = false;
      started_ = false;
      state_ = {};
      trace_ = json::array();
      lastTrace_ = -1.0;
      continue;
    }
    if (!targetMet) r.end = FitJobEnd::TargetMissed;
    return r;
  }
}

FitJobResult FitJob::fitRound(const FitJobEvents& events) {
  GradientBackend& backend = *backend_.backend;
  FitSettings& s = spec_.settings;
  const HierarchySettings& h = spec_.hierarchy;
  FitJobResult r;
  if (!started_ && spec_.chooseModel && spec_.targetSe > 0 && !growing_) {
    // J, Np and the parameterization from trial fits of a sample of the finest level.
    r.choice = chooseModel(pyramid_.finest(), spec_.targetSe, s, spec_.limits, backend, inputMax_);
    s = r.choice->settings;
    for (const SelectionTrial& t : r.choice->trials)
      if (events.say)
        events.say(format("trial J = %d, Np = %d, %s: SE %.4f%% (%.1f s)%s", t.lobes, t.variates,
                          toString(t.parameterization).c_str(), t.seRatioPercent, t.seconds,
                          t.meets ? "  meets" : ""));
    if (!r.choice->meetsTarget) {
      // Nothing within the limits will do: say so before spending the fit's time.
      r.end = FitJobEnd::Unreachable;
      r.report = {{"model_selection", selectionReport(*r.choice, spec_.targetSe)},
                  {"target_met", false}};
      return r;
    }
    if (events.say)
      events.say(format("chose J = %d, Np = %d, %s", s.lobes, s.variates,
                        toString(s.parameterization).c_str()));
    selection_ = selectionReport(*r.choice, spec_.targetSe);
    growing_ = true;
  }
  HierarchicalFitter fitter(pyramid_, s, h, backend, inputMax_);
  r.levelCount = fitter.levelCount();
  const json id = identity();
  if (!started_) {
    started_ = true;
    if (spec_.resume) {
      if (!std::filesystem::exists(spec_.checkpointPath))
        throw InputError(spec_.checkpointPath + ": no checkpoint to resume from");
      state_ = readCheckpoint(spec_.checkpointPath, id);
      if (events.resumed) events.resumed(state_);
    }
    if (seed_ || !from_.empty()) {
      // Incremental J: every level starts from an earlier fit with fewer lobes.
      if (spec_.resume) throw InputError("fit: --from and --resume exclude each other");
      if (!h.enabled) throw InputError("fit: --from needs the hierarchy (drop --no-hierarchy)");
      const Project old = seed_ ? std::move(*seed_) : loadProject(from_);
      seed_.reset();
      if (old.settings.variates != s.variates || old.settings.lobes >= s.lobes)
        throw InputError(from_ + ": has J=" + std::to_string(old.settings.lobes) +
                         ", Np=" + std::to_string(old.settings.variates) +
                         "; --from needs the same Np and fewer lobes than --lobes " +
                         std::to_string(s.lobes));
      if (int(old.levels.size()) + 1 != fitter.levelCount())
        throw InputError(from_ + ": has " + std::to_string(old.levels.size() + 1) +
                         " levels, the input's pyramid has " + std::to_string(fitter.levelCount()));
      for (int i = 0; i + 1 < fitter.levelCount(); ++i)
        if (old.levels[std::size_t(i)].width != fitter.store(i).width() ||
            old.levels[std::size_t(i)].height != fitter.store(i).height())
          throw InputError(from_ + ": level " + std::to_string(i) + " does not match the input");
      for (const ProjectLevel& l : old.levels) state_.seed.push_back(l.params);
      state_.seed.push_back(old.params);
      state_.seedLobes = old.settings.lobes;
    }
  }

  // Set by the progress callback (which may run on the fitter's heartbeat thread).
  std::atomic<bool> hitTimeLimit{false}, reachedTarget{false};
  HierarchicalFitter::Control ctl;
  ctl.progress = [&](const HierarchyEvent& e) {
    if (e.seconds - lastTrace_ >= 0.25 || trace_.empty() || e.levelEnd) {
      trace_.push_back({{"t", secondsBefore_ + e.seconds},
                        {"se_ratio_percent", e.seRatioPercent},
                        {"E", e.E},
                        {"level", e.level},
                        {"pass", e.pass}});
      lastTrace_ = e.seconds;
    }
    r.lastSeRatioPercent = e.seRatioPercent;
    if (events.progress) events.progress(e);
    if (spec_.timeLimit > 0 && secondsBefore_ + e.seconds >= spec_.timeLimit) hitTimeLimit = true;
    // The target is judged on the finest level only.
    if (spec_.targetSe > 0 && e.level + 1 == e.levelCount && e.pass > 0 &&
        e.seRatioPercent <= spec_.targetSe)
      reachedTarget = true;
  };
  ctl.cancelled = [&] {
    return hitTimeLimit || reachedTarget || (events.stopRequested && events.stopRequested());
  };
  ctl.checkpoint = [&](const HierarchyState& st) {
    if (!spec_.checkpointPath.empty()) writeCheckpoint(spec_.checkpointPath, st, id);
    if (events.state) events.state(fitter, st);
  };
  ctl.checkpointSeconds = spec_.checkpointSeconds;
  state_ = fitter.run(ctl, std::move(state_));

  const bool finestReached = state_.level + 1 == fitter.levelCount() && !state_.params.empty() &&
                             state_.params.size() == std::size_t(fitter.levelCount());
  const bool stopRequested = !state_.done && !hitTimeLimit && !reachedTarget;
  if (!state_.done) {
    if (!spec_.checkpointPath.empty()) writeCheckpoint(spec_.checkpointPath, state_, id);
    if (!finestReached || stopRequested) {
      r.end = FitJobEnd::Stopped;
      r.timeLimitHit = hitTimeLimit;
      r.state = state_;
      return r;
    }
  } else if (events.state) {
    events.state(fitter, state_);
  }

  FitRunInfo run;
  run.input = spec_.input;
  run.settings = s;
  run.hierarchy = h;
  run.trace = trace_;
  run.secondsBefore = secondsBefore_;
  run.glRenderer = backend_.glRenderer;
  run.threads = spec_.threads;
  Project project = assembleProject(fitter, state_, run, backend, inputMax_);
  // Editable fits: lobe j is the j-th largest by mean energy of what is kept (storage
  // solves mu again, project/StoredParameters.h), one order for every texel of every
  // level, so that the order never differs between neighbours.
  if (s.editable && state_.done) {
    const ParameterLayout L = s.layout();
    const std::vector<int> slot = energyOrder(L, project.params);
    const auto permute = [&](std::vector<double>& level) {
      for (std::size_t t = 0; t + std::size_t(L.size()) <= level.size(); t += std::size_t(L.size()))
        permuteLobes(L, slot, level.data() + t);
    };
    permute(project.params);
    for (ProjectLevel& level : project.levels) permute(level.params);
    for (std::vector<double>& level : state_.params) permute(level);
  }
  json& report = project.report;
  if (growing_) {
    report["model_selection"] = selection_;
    report["model_selection"]["rounds"] = rounds_;
  }
  if (spec_.targetSe > 0)
    report["target_met"] = report["se_ratio_percent"].get<double>() <= spec_.targetSe;
  if (state_.abnormal > 0)
    log::info("fit: " + std::to_string(state_.abnormal) +
              " L-BFGS-B solves ended abnormally (no decrease along the search direction); "
              "each kept its best point");
  report["stopped"] = hitTimeLimit ? "time-limit" : reachedTarget ? "target-se" : "converged";
  if (!spec_.output.empty()) saveProject(spec_.output, project);
  if (state_.done && !spec_.checkpointPath.empty()) std::filesystem::remove(spec_.checkpointPath);
  if (events.roundDone) events.roundDone(project, state_);
  r.end = hitTimeLimit    ? FitJobEnd::TimeLimit
          : reachedTarget ? FitJobEnd::TargetReached
                          : FitJobEnd::Converged;
  r.timeLimitHit = hitTimeLimit;
  r.report = report;
  r.state = state_;
  r.project = std::move(project);
  return r;
}

}  // namespace lobe
