#pragma once
// One fit from the input's pyramid to a project, for `lobe fit` and lobe-studio's
// fit panel alike: the hierarchy run (fit/HierarchicalFitter.h), model selection
// and J growth for a target SE (fit/ModelSelection.h, section 7.1), the error
// against time (the report's "trace"), the time limit and the target, checkpoint
// files and --resume (project/Checkpoint.h), and the project with its report
// (project/FitResult.h). The front-ends only translate: arguments or widgets into
// a FitJobSpec, FitJobEvents into terminal lines or Qt signals.

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "lobe/fit/FitSettings.h"
#include "lobe/fit/GradientBackend.h"
#include "lobe/fit/HierarchicalFitter.h"
#include "lobe/fit/ModelSelection.h"
#include "lobe/project/Project.h"

namespace lobe {

class Pyramid;

// A gradient backend and what the report says about it.
struct FitBackend {
  std::unique_ptr<GradientBackend> backend;
  std::string glRenderer;  // GL_RENDERER when it is the GL backend; empty otherwise
};
// Called once, on the thread that runs the job (a GL context has one owner thread).
using BackendFactory = std::function<FitBackend()>;

struct FitJobSpec {
  std::string input;                 // as given (report, project, checkpoint identity)
  std::uint64_t inputSignature = 0;  // the input's, for the checkpoint identity
  FitSettings settings;
  HierarchySettings hierarchy;
  int threads = 0;  // as the report states them

  // Where the project is saved after each round; empty: not saved (the GUI's
  // document takes the result).
  std::string output;
  // Checkpoint file, written every checkpointSeconds and on a stop; empty: none.
  std::string checkpointPath;
  double checkpointSeconds = 60.0;
  bool resume = false;  // continue from checkpointPath
  std::string from;     // a project with fewer lobes (same Np) to start every level from

  double timeLimit = 0.0;  // seconds of fitting (over all rounds); 0: none
  double targetSe = 0.0;   // SE ratio in percent to reach at the finest level; 0: none
  // With targetSe: J, Np and the parameterization by trial fits, then J grows
  // until the target is met or limits.maxLobes is reached.
  bool chooseModel = false;
  SelectionLimits limits;
};

struct FitJobEvents {
  // Every event of the fitter (progress, about ten a second).
  std::function<void(const HierarchyEvent&)> progress;
  // A line for the user: the trials and the choice of model selection, J growth.
  std::function<void(const std::string&)> say;
  // Polled: true stops the fit, keeping its state (a pause or a cancel).
  std::function<bool()> stopRequested;
  // The fitter's state every checkpointSeconds and when a run ends (error maps).
  std::function<void(const HierarchicalFitter&, const HierarchyState&)> state;
  // The checkpoint that --resume continues from, once read.
  std::function<void(const HierarchyState&)> resumed;
  // Each round's project (saved already when FitJobSpec::output is set), before
  // J grows for the next round or the job ends.
  std::function<void(const Project&, const HierarchyState&)> roundDone;
};

enum class FitJobEnd {
  Converged,      // the finest level converged
  TimeLimit,      // stopped at FitJobSpec::timeLimit
  TargetReached,  // stopped when the finest level reached targetSe
  TargetMissed,   // converged above targetSe, J could not grow further
  Unreachable,    // model selection found nothing within the limits: nothing fitted
  Stopped,        // stopRequested, or a stop before the finest level (no project)
};

struct FitJobResult {
  FitJobEnd end = FitJobEnd::Converged;
  std::optional<Project> project;  // when the finest level was reached
  // The project's report; for Unreachable the model selection's.
  nlohmann::json report;
  HierarchyState state;  // of the last run
  int levelCount = 0;
  bool timeLimitHit = false;
  double lastSeRatioPercent = 100.0;  // of the last progress event
  std::optional<ModelChoice> choice;  // of model selection
};

class FitJob {
 public:
  FitJob(const Pyramid& pyramid, double inputMax, BackendFactory backend, FitJobSpec spec);
  ~FitJob();

  // Runs until the fit ends or stops. After FitJobEnd::Stopped without a stop by
  // time limit, run() again continues where it stopped.
  FitJobResult run(const FitJobEvents& events);
  // The settings the next run() continues with; the window radii stay, since the
  // state's shape depends on them.
  void changeHierarchy(const HierarchySettings& changed);
  // Destroys the backend (a GL context takes a while to tear down).
  void releaseBackend();

  const FitJobSpec& spec() const { return spec_; }

 private:
  FitJobResult fitRound(const FitJobEvents& events);
  nlohmann::json identity() const;

  const Pyramid& pyramid_;
  double inputMax_;
  BackendFactory factory_;
  FitBackend backend_;
  FitJobSpec spec_;

  HierarchyState state_;
  bool started_ = false;         // the first run() has read the checkpoint or the seed
  std::string from_;             // the project this round starts from ("" = none)
  std::optional<Project> seed_;  // that project, when the previous round made it
  double secondsBefore_ = 0.0;   // fitting time of the earlier rounds
  nlohmann::json trace_ = nlohmann::json::array();
  double lastTrace_ = -1.0;
  nlohmann::json selection_;  // the trials' report, with the rounds
  nlohmann::json rounds_ = nlohmann::json::array();
  bool growing_ = false;  // J grows on a miss (model selection ran)
};

}  // namespace lobe
