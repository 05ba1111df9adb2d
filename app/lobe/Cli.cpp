// The `lobe` subcommands of docs/CLI.md. Every expected failure arrives here as
// InputError (exit 2) or WorkError (exit 1) and leaves as one line on stderr.

#include "Cli.h"
#include "CliArgs.h"
#include "ExportCommand.h"
#include "RenderCommand.h"
#include "ReportCommand.h"

#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "lobe/baseline/PcaBaseline.h"
#include "lobe/baseline/TensorBaseline.h"
#include "lobe/btf/Btf.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/FitResult.h"
#include "lobe/fit/HierarchicalFitter.h"
#include "lobe/fit/ModelSelection.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/gpu/GlGradientBackend.h"
#include "lobe/io/FolderLayouts.h"
#include "lobe/io/ImageFile.h"
#include "lobe/io/Input.h"
#include "lobe/io/NativeStore.h"
#include "lobe/io/Ubo2014Writer.h"
#include "lobe/metrics/Metrics.h"
#include "lobe/project/Project.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"
#include "lobe/util/Log.h"

namespace lobe::cli {
namespace {

using nlohmann::json;

const char* kUsage =
    "usage: lobe <command> [options]\n"
    "  sample -o DIR [--layout ubo2003|utia|atrium|btf|native] [--size N] [--material NAME]\n"
    "      [--seed S] [--image jpg|png|exr|hdr] [--components K]\n"
    "  info INPUT [--json]\n"
    "  slice INPUT --light T,P --view T,P -o IMAGE(.exr|.png|.hdr)\n"
    "  fit INPUT -o PROJECT [--lobes J] [--variates Np] [--param optimized|fixed]\n"
    "      [--smooth MU,XI,LAMBDA,LX,ALPHA] [--no-hierarchy] [--passes N] [--finest-passes N]\n"
    "      [--resume] [--backend cpu|gl|auto]\n"
    "      [--from PROJECT (add lobes to an earlier fit)] [--fine-iterations N]\n"
    "      [--fine-lm-iterations N] [--polish FRACTION] [--polish-iterations N] [--polish-stride "
    "S]\n"
    "      [--rescue FRACTION] [--no-align] [--lambda-max L (bandwidth bound, 32)]\n"
    "      [--threads N] [--seed S] [--time-limit SEC] [--target-se PERCENT] [--report FILE]\n"
    "      [--max-lobes J] [--max-variates Np] (with --target-se and no --lobes: J, Np and the\n"
    "      parameterization are chosen by trial fits)\n"
    "      [--mu exact|lbfgsb] [--growth all|incremental] [--rounds N] [--joint-iterations N]\n"
    "      [--lm-iterations N] [--replace-passes N] [--init greedy|paper]\n"
    "  eval PROJECT [--against INPUT] [--json] [--baseline pca|tensor|pca,tensor] [--bytes N]\n"
    "      [--backend cpu|gl|auto]\n"
    "  report REPORT.json [REPORT2.json ...] -o PLOT.svg|PLOT.png [--title T] [--labels A,B,...]\n"
    "  render PROJECT (--light T,P --view T,P | --scene SCENE.json) -o IMAGE [--backend gl|cpu]\n"
    "      [--mode filter|reconstruct|raw] [--level N] [--size WxH] [--input INPUT]\n"
    "  export PROJECT --preset exr|gltf|unity|unreal|godot [--scene SCENE.json] -o DIR\n"
    "      [--input INPUT|none] [--json]\n"
    "INPUT: an image folder (UBO2003, UTIA, ATRIUM), a UBO2014 .btf, a native store (.lbtf),\n"
    "       or @default (the embedded sample) / @MATERIAL[:SIZE]\n";

// A progress bar on a terminal, plain lines every few seconds otherwise.
class Progress {
 public:
  Progress() : tty_(isatty(STDERR_FILENO)) {}
  void update(const FitStatus& s) {
    const auto now = std::chrono::steady_clock::now();
    if (tty_) {
      const int width = 30;
      const int filled = s.texelsTotal ? width * s.texelsDone / s.texelsTotal : 0;
      std::fprintf(stderr, "\r[%s%s] %-24s SE %8.4f%%  %6.1fs", std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), s.stage.substr(0, 24).c_str(),
                   s.seRatioPercent, s.seconds);
      std::fflush(stderr);
    } else if (now - last_ > std::chrono::seconds(5)) {
      std::fprintf(stderr, "lobe: %.1fs %s %d/%d SE %.4f%%\n", s.seconds, s.stage.c_str(),
                   s.texelsDone, s.texelsTotal, s.seRatioPercent);
      last_ = now;
    }
  }
  void finish() {
    if (tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool tty_;
  std::chrono::steady_clock::time_point last_{};
};

void writeJson(const std::string& path, const json& j) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw WorkError(path + ": cannot write report");
    out << j.dump(2) << "\n";
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw WorkError(path + ": cannot write report (" + ec.message() + ")");
}

int cmdSample(int argc, char** argv) {
  Args a(argc, argv, 2, {},
         {"-o", "--layout", "--size", "--material", "--seed", "--image", "--components"});
  if (!a.has("-o")) throw InputError("sample: -o DIR is required");
  synth::MaterialSpec spec;
  spec.name = a.get("--material", "default");
  spec.width = spec.height = int(a.integer("--size", 32, 1, 4096));
  spec.seed = std::uint64_t(a.integer("--seed", 1, 0, 1L << 62));
  const auto names = synth::materialNames();
  if (std::find(names.begin(), names.end(), spec.name) == names.end())
    throw InputError("sample: unknown material '" + spec.name + "'");
  const std::string layout = a.get("--layout", "native");
  const std::string out = a.get("-o");
  const std::map<std::string, std::string> defaultImage = {
      {"ubo2003", "jpg"}, {"utia", "png"}, {"atrium", "hdr"}};
  if (layout != "native" && layout != "btf" && !defaultImage.count(layout))
    throw InputError("sample: --layout must be ubo2003, utia, atrium, btf or native, got '" +
                     layout + "'");
  const Btf btf = synth::generate(spec);
  if (layout == "native" || layout == "btf") {
    const std::string ext = layout == "native" ? ".lbtf" : ".btf";
    std::filesystem::path p(out);
    if (p.extension() != ext) {
      std::filesystem::create_directories(p);
      p /= "btf" + ext;
    }
    if (layout == "native")
      io::writeNative(p.string(), btf);
    else
      io::writeUbo2014Dfmf(p.string(), btf, int(a.integer("--components", 32, 1, 4096)));
    std::printf("%s\n", p.string().c_str());
    return 0;
  }
  const io::FolderLayout folder = layout == "ubo2003" ? io::FolderLayout::Ubo2003
                                  : layout == "utia"  ? io::FolderLayout::Utia
                                                      : io::FolderLayout::Atrium;
  io::writeFolder(out, btf, folder, a.get("--image", defaultImage.at(layout)));
  std::printf("%s\n", out.c_str());
  return 0;
}

int cmdInfo(int argc, char** argv) {
  Args a(argc, argv, 2, {"--json"}, {});
  const std::string input = a.onlyPositional("INPUT");
  const auto source = io::openInput(input);
  for (const std::string& w : source->warnings()) log::warning(w);
  // The value range needs every value: it comes from the texel-major store,
  // which a fit would build anyway (generated inputs are scanned in memory).
  float mn = 0.0f, mx = 0.0f;
  if (source->format() == "generated") {
    std::vector<float> all(std::size_t(source->texelCount()) * std::size_t(source->pairCount()) *
                           3);
    source->readTexelRows(0, source->height(), all.data());
    const auto [lo, hi] = std::minmax_element(all.begin(), all.end());
    mn = *lo;
    mx = *hi;
  } else {
    std::tie(mn, mx) = io::inputStore(*source).valueRange();
  }
  json j;
  j["format"] = source->format();
  j["width"] = source->width();
  j["height"] = source->height();
  j["views"] = source->sampling().viewCount();
  j["lights"] = source->sampling().lightCount();
  j["pairs"] = source->pairCount();
  j["channels"] = Btf::kChannels;
  j["min"] = double(mn);
  j["max"] = double(mx);
  j["bytes"] = std::size_t(source->texelCount()) * std::size_t(source->pairCount()) * 3 * 2;
  if (a.has("--json")) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    for (auto& [k, v] : j.items()) std::printf("%-9s %s\n", k.c_str(), v.dump().c_str());
  }
  return 0;
}

int cmdSlice(int argc, char** argv) {
  Args a(argc, argv, 2, {}, {"--light", "--view", "-o"});
  const std::string input = a.onlyPositional("INPUT");
  if (!a.has("--light") || !a.has("--view") || !a.has("-o"))
    throw InputError("slice: --light T,P --view T,P -o IMAGE are required");
  const Direction light = parseDirection("--light", a.get("--light"));
  const Direction view = parseDirection("--view", a.get("--view"));
  const auto source = io::openInput(input);
  for (const std::string& w : source->warnings()) log::warning(w);
  const Sampling& S = source->sampling();
  const io::NearestPair near = io::nearestPair(S, light, view);
  // Half a degree: the folder layouts name directions in whole degrees.
  constexpr double kToleranceDeg = 0.5;
  if (near.lightMissDeg > kToleranceDeg || near.viewMissDeg > kToleranceDeg) {
    char buf[256];
    const Direction& l = S.lights()[std::size_t(near.light)];
    const Direction& v = S.views()[std::size_t(near.view)];
    std::snprintf(buf, sizeof buf,
                  ": the pair (light %s, view %s) is not measured; the nearest is light %g,%g "
                  "view %g,%g",
                  a.get("--light").c_str(), a.get("--view").c_str(), l.thetaDeg, l.phiDeg,
                  v.thetaDeg, v.phiDeg);
    throw InputError(input + buf);
  }
  std::vector<float> rgb(std::size_t(source->texelCount()) * 3);
  source->readPair(near.k, rgb.data());
  io::writeImage(a.get("-o"), source->width(), source->height(), rgb.data());
  std::printf("%s\n", a.get("-o").c_str());
  return 0;
}

// "MU,XI,LAMBDA,LX,ALPHA": the five betas of Eq. (15).
SmoothnessWeights parseSmooth(const std::string& v) {
  SmoothnessWeights w;
  std::size_t pos = 0;
  for (int i = 0; i < 5; ++i) {
    const std::size_t comma = v.find(',', pos);
    if ((i < 4) != (comma != std::string::npos))
      throw InputError("--smooth expects five numbers MU,XI,LAMBDA,LX,ALPHA, got '" + v + "'");
    const std::string item =
        v.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    char* end = nullptr;
    w.beta[std::size_t(i)] = std::strtod(item.c_str(), &end);
    if (item.empty() || *end || !std::isfinite(w.beta[std::size_t(i)]) ||
        w.beta[std::size_t(i)] < 0)
      throw InputError("--smooth: '" + item + "' is not a non-negative number");
    pos = comma + 1;
  }
  return w;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// --target-se without --lobes: after the trials pick J, a fit that misses the
// target grows J (section 7.1's incremental J, through --from) and fits again,
// until the target is met or --max-lobes is reached. Each round is a cmdFit of
// its own; this carries what the rounds share.
struct TargetGrowth {
  bool active = false;         // this cmdFit is a growth round
  double secondsBefore = 0.0;  // fitting time of the earlier rounds
  nlohmann::json selection;    // the trials' report
  nlohmann::json rounds = nlohmann::json::array();
  int maxLobes = 32;
};
TargetGrowth gGrowth;

// The arguments of the next round: the user's, with J and the start replaced.
std::vector<std::string> growthArguments(int argc, char** argv, const std::string& output,
                                         const FitSettings& s, int lobes) {
  std::vector<std::string> out;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--resume") continue;
    if (arg == "--lobes" || arg == "--from" || arg == "--variates" || arg == "--param") {
      ++i;  // and its value
      continue;
    }
    out.push_back(arg);
  }
  for (const std::string& a :
       {std::string("--from"), output, std::string("--lobes"), std::to_string(lobes),
        std::string("--variates"), std::to_string(s.variates), std::string("--param"),
        toString(s.parameterization)})
    out.push_back(a);
  return out;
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

// The gradient backend of --backend cpu|gl|auto (docs/CLI.md; cpu by default). gl needs an
// OpenGL 4.3 core context, made headless on this thread (which then owns it): without
// one, gl is a usage error (exit 2) that says what is missing, and auto falls back to
// cpu with a warning. `renderer` receives GL_RENDERER when the GL backend is used.
std::unique_ptr<GradientBackend> makeBackend(const std::string& command, const std::string& name,
                                             std::string& renderer) {
  if (name != "cpu" && name != "gl" && name != "auto")
    throw InputError(command + ": --backend must be cpu, gl or auto, got '" + name + "'");
  if (name == "cpu") return std::make_unique<CpuGradientBackend>();
  try {
    auto gl = std::make_unique<gpu::GlGradientBackend>();
    renderer = gl->context().renderer();
    return gl;
  } catch (const gpu::GpuUnavailable& e) {
    const std::string kWhat = "OpenGL 4.3 core is not available";
    std::string why = e.what();
    if (why.rfind(kWhat, 0) != 0) why = kWhat + " (" + why + ")";
    if (name == "gl") throw InputError(command + ": --backend gl: " + why);
    log::warning(command + ": --backend auto: " + why + "; using the cpu backend");
    return std::make_unique<CpuGradientBackend>();
  }
}

int cmdFit(int argc, char** argv) {
  Args a(argc, argv, 2, {"--resume", "--no-hierarchy", "--no-align"},
         {"-o",
          "--lobes",
          "--variates",
          "--param",
          "--smooth",
          "--backend",
          "--threads",
          "--seed",
          "--time-limit",
          "--target-se",
          "--report",
          "--mu",
          "--growth",
          "--rounds",
          "--joint-iterations",
          "--lm-iterations",
          "--replace-passes",
          "--init",
          "--passes",
          "--fine-iterations",
          "--band-texels",
          "--checkpoint-seconds",
          "--from",
          "--finest-passes",
          "--max-lobes",
          "--max-variates",
          "--rescue",
          "--polish",
          "--polish-iterations",
          "--polish-stride",
          "--lambda-max",
          "--fine-lm-iterations"});
  const std::string input = a.onlyPositional("INPUT");
  if (!a.has("-o")) throw InputError("fit: -o PROJECT is required");
  const std::string output = a.get("-o");
  std::string glRenderer;
  const std::unique_ptr<GradientBackend> backendOwner =
      makeBackend("fit", a.get("--backend", "cpu"), glRenderer);
  GradientBackend& backend = *backendOwner;

  FitSettings s;
  s.lobes = int(a.integer("--lobes", 8, 1, 64));
  s.variates = int(a.integer("--variates", 3, 1, 8));
  s.parameterization = parseParameterization(a.get("--param", "optimized"));
  s.seed = std::uint64_t(a.integer("--seed", 1, 0, 1L << 62));
  const std::string mu = a.get("--mu", "exact");
  if (mu != "exact" && mu != "lbfgsb") throw InputError("fit: --mu must be exact or lbfgsb");
  s.muSolve = mu == "exact" ? MuSolve::Exact : MuSolve::Lbfgsb;
  const std::string growth = a.get("--growth", "all");
  if (growth != "incremental" && growth != "all")
    throw InputError("fit: --growth must be incremental or all");
  s.growth = growth == "all" ? LobeGrowth::AllAtOnce : LobeGrowth::Incremental;
  s.maxRounds = int(a.integer("--rounds", s.maxRounds, 0, 1000));
  s.jointIterations = int(a.integer("--joint-iterations", s.jointIterations, 0, 100000));
  s.lmIterations = int(a.integer("--lm-iterations", s.lmIterations, 0, 100000));
  s.replacementPasses = int(a.integer("--replace-passes", s.replacementPasses, 0, 100));
  s.lambdaMax = a.number("--lambda-max", s.lambdaMax);
  const std::string init = a.get("--init", "greedy");
  if (init != "greedy" && init != "paper") throw InputError("fit: --init must be greedy or paper");
  s.initialGuess = init == "paper" ? InitialGuessMethod::Paper : InitialGuessMethod::Greedy;
  s.validate();
  HierarchySettings h;
  h.enabled = !a.has("--no-hierarchy");
  if (a.has("--smooth")) h.smoothness = parseSmooth(a.get("--smooth"));
  h.maxPasses = int(a.integer("--passes", h.maxPasses, 1, 100));
  h.finestPasses = int(a.integer("--finest-passes", h.finestPasses, 0, 100));
  h.fineEffort.jointIterations =
      int(a.integer("--fine-iterations", h.fineEffort.jointIterations, 0, 100000));
  h.fineEffort.lmIterations =
      int(a.integer("--fine-lm-iterations", h.fineEffort.lmIterations, 0, 100000));
  h.bandTexels = std::size_t(a.integer("--band-texels", long(h.bandTexels), 1, 1L << 30));
  h.rescueFraction = a.number("--rescue", h.rescueFraction);
  h.alignLobes = !a.has("--no-align");
  h.polishFraction = a.number("--polish", h.polishFraction);
  h.polishIterations = int(a.integer("--polish-iterations", h.polishIterations, 1, 1000));
  h.polishHessianStride = int(a.integer("--polish-stride", h.polishHessianStride, 1, 1024));
  h.validate();
  const int threads = int(a.integer("--threads", 0, 0, 1024));
  const double timeLimit = a.number("--time-limit", 0.0);
  const double targetSe = a.number("--target-se", 0.0);
  std::optional<tbb::global_control> control;
  if (threads > 0) control.emplace(tbb::global_control::max_allowed_parallelism, threads);
  const int usedThreads =
      int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));

  const auto source = io::openInput(input);
  for (const std::string& w : source->warnings()) log::warning(w);
  TexelStore finest = io::inputStore(*source);
  const std::uint64_t signature = source->signature();
  const auto [lo, hi] = finest.valueRange();
  const double inputMax = std::max(std::abs(double(lo)), std::abs(double(hi)));
  Pyramid pyramid = Pyramid::build(std::move(finest));
  // --target-se without --lobes: J, Np and the parameterization come from trial
  // fits of a sample of the finest level (fit/ModelSelection.h).
  std::optional<ModelChoice> choice;
  if (targetSe > 0 && !a.has("--lobes") && !a.has("--from") && !gGrowth.active) {
    SelectionLimits limits;
    limits.maxLobes = int(a.integer("--max-lobes", limits.maxLobes, 1, 64));
    limits.maxVariates = int(a.integer("--max-variates", limits.maxVariates, 1, 8));
    choice = chooseModel(pyramid.finest(), targetSe, s, limits, backend, inputMax);
    s = choice->settings;
    for (const SelectionTrial& t : choice->trials)
      std::printf("trial J = %d, Np = %d, %s: SE %.4f%% (%.1f s)%s\n", t.lobes, t.variates,
                  toString(t.parameterization).c_str(), t.seRatioPercent, t.seconds,
                  t.meets ? "  meets" : "");
    std::fflush(stdout);
    if (!choice->meetsTarget) {
      // Say so before spending the fit's time: nothing within the limits will do.
      if (a.has("--report"))
        writeJson(a.get("--report"),
                  {{"model_selection", selectionReport(*choice, targetSe)}, {"target_met", false}});
      std::fprintf(stderr,
                   "lobe: fit: the target SE ratio of %g%% cannot be met within --max-lobes %d "
                   "and --max-variates %d: the best trial reached %.4f%% (J = %d, Np = %d), and "
                   "about %.3g%% is expected at J = %d; nothing was fitted\n",
                   targetSe, limits.maxLobes, limits.maxVariates, choice->trialSeRatioPercent,
                   s.lobes, s.variates, choice->projectedSeRatioPercent, limits.maxLobes);
      return 1;
    }
    std::printf("chose J = %d, Np = %d, %s\n", s.lobes, s.variates,
                toString(s.parameterization).c_str());
    std::fflush(stdout);
    gGrowth.selection = selectionReport(*choice, targetSe);
    gGrowth.maxLobes = limits.maxLobes;
  }
  const bool growOnMiss = choice.has_value() || gGrowth.active;
  HierarchicalFitter fitter(pyramid, s, h, backend, inputMax);

  // A checkpoint only continues the same fit of the same data.
  json settingsJson = {{"lobes", s.lobes},
                       {"variates", s.variates},
                       {"parameterization", toString(s.parameterization)},
                       {"seed", s.seed},
                       {"mu", mu},
                       {"growth", growth},
                       {"rounds", s.maxRounds},
                       {"joint_iterations", s.jointIterations},
                       {"lm_iterations", s.lmIterations},
                       {"replace_passes", s.replacementPasses},
                       {"init", init}};
  const json identity = {{"input_signature", hex64(signature)},
                         {"settings", settingsJson},
                         {"hierarchy", h.toJson()},
                         {"from", a.get("--from", "")},
                         {"version", LOBE_VERSION}};
  const std::string checkpointPath = output + ".checkpoint";
  HierarchyState state;
  if (a.has("--resume")) {
    if (!std::filesystem::exists(checkpointPath))
      throw InputError(checkpointPath + ": no checkpoint to resume from");
    state = readCheckpoint(checkpointPath, identity);
    std::fprintf(stderr, "lobe: resuming at level %d, pass %d, band %d (%.1f s fitted)\n",
                 state.level + 1, state.pass + 1, state.band, state.seconds);
  }

  if (a.has("--from")) {
    // Incremental J: start every level from an earlier fit with fewer lobes.
    if (a.has("--resume")) throw InputError("fit: --from and --resume exclude each other");
    if (!h.enabled) throw InputError("fit: --from needs the hierarchy (drop --no-hierarchy)");
    const std::string from = a.get("--from");
    const Project old = loadProject(from);
    if (old.settings.variates != s.variates || old.settings.lobes >= s.lobes)
      throw InputError(from + ": has J=" + std::to_string(old.settings.lobes) + ", Np=" +
                       std::to_string(old.settings.variates) + "; --from needs the same Np and " +
                       "fewer lobes than --lobes " + std::to_string(s.lobes));
    if (int(old.levels.size()) + 1 != fitter.levelCount())
      throw InputError(from + ": has " + std::to_string(old.levels.size() + 1) +
                       " levels, the input's pyramid has " + std::to_string(fitter.levelCount()));
    for (int i = 0; i + 1 < fitter.levelCount(); ++i)
      if (old.levels[std::size_t(i)].width != fitter.store(i).width() ||
          old.levels[std::size_t(i)].height != fitter.store(i).height())
        throw InputError(from + ": level " + std::to_string(i) + " does not match the input");
    for (const ProjectLevel& l : old.levels) state.seed.push_back(l.params);
    state.seed.push_back(old.params);
    state.seedLobes = old.settings.lobes;
  }

  json trace = json::array();
  Progress progress;
  // Set by the progress callback (which may run on the fitter's heartbeat thread).
  std::atomic<bool> hitTimeLimit{false}, reachedTarget{false};
  double lastSe = 100.0, lastTrace = -1.0;
  HierarchicalFitter::Control ctl;
  ctl.progress = [&](const HierarchyEvent& e) {
    if (e.seconds - lastTrace >= 0.25 || trace.empty()) {
      trace.push_back({{"t", gGrowth.secondsBefore + e.seconds},
                       {"se_ratio_percent", e.seRatioPercent},
                       {"E", e.E},
                       {"level", e.level},
                       {"pass", e.pass}});
      lastTrace = e.seconds;
    }
    lastSe = e.seRatioPercent;
    FitStatus fs;
    fs.stage = e.stage;
    fs.texelsDone = e.texelsDone;
    fs.texelsTotal = e.texelsTotal;
    fs.seconds = e.seconds;
    fs.seRatioPercent = e.seRatioPercent;
    progress.update(fs);
    if (timeLimit > 0 && gGrowth.secondsBefore + e.seconds >= timeLimit) hitTimeLimit = true;
    // The target is judged on the finest level only.
    if (targetSe > 0 && e.level + 1 == e.levelCount && e.pass > 0 && e.seRatioPercent <= targetSe)
      reachedTarget = true;
  };
  ctl.cancelled = [&] { return hitTimeLimit || reachedTarget; };
  ctl.checkpoint = [&](const HierarchyState& st) { writeCheckpoint(checkpointPath, st, identity); };
  ctl.checkpointSeconds = a.number("--checkpoint-seconds", 60.0);
  state = fitter.run(ctl, std::move(state));
  progress.finish();

  const bool finestReached = state.level + 1 == fitter.levelCount() && !state.params.empty() &&
                             state.params.size() == std::size_t(fitter.levelCount());
  if (!state.done) {
    writeCheckpoint(checkpointPath, state, identity);
    if (!finestReached) {
      std::fprintf(stderr,
                   "lobe: fit: stopped %s at level %d of %d (SE %.4f%%); no project written, "
                   "continue with --resume (checkpoint %s)\n",
                   hitTimeLimit ? "at the time limit" : "early", state.level + 1,
                   fitter.levelCount(), lastSe, checkpointPath.c_str());
      return 1;
    }
  }

  FitRunInfo run;
  run.input = input;
  run.settings = s;
  run.hierarchy = h;
  run.trace = trace;
  run.secondsBefore = gGrowth.secondsBefore;
  run.glRenderer = glRenderer;
  run.threads = usedThreads;
  Project project = assembleProject(fitter, state, run, backend, inputMax);
  json& report = project.report;
  if (growOnMiss) {
    report["model_selection"] = gGrowth.selection;
    report["model_selection"]["rounds"] = gGrowth.rounds;
  }
  if (targetSe > 0) report["target_met"] = report["se_ratio_percent"].get<double>() <= targetSe;
  if (state.abnormal > 0)
    log::info("fit: " + std::to_string(state.abnormal) +
              " L-BFGS-B solves ended abnormally (no decrease along the search direction); "
              "each kept its best point");
  report["stopped"] = hitTimeLimit ? "time-limit" : reachedTarget ? "target-se" : "converged";
  saveProject(output, project);
  if (state.done) std::filesystem::remove(checkpointPath);
  if (a.has("--report")) writeJson(a.get("--report"), report);
  std::printf("SE ratio %.4f%%  PSNR %.2f dB  compression %.1f:1  %.1f s\n",
              report["se_ratio_percent"].get<double>(), report["psnr_db"].get<double>(),
              report["compression_ratio"].get<double>(), state.seconds);
  if (hitTimeLimit) {
    std::fprintf(stderr, "lobe: fit: stopped at the time limit of %g s (SE %.4f%%)\n", timeLimit,
                 lastSe);
    return 1;
  }
  if (growOnMiss && !report["target_met"].get<bool>() && s.lobes < gGrowth.maxLobes && h.enabled &&
      !hitTimeLimit) {
    const int next = std::min(gGrowth.maxLobes, std::max(s.lobes + 1, (s.lobes * 3 + 1) / 2));
    std::printf("SE %.4f%% misses the target of %g%% with J = %d: growing to J = %d\n",
                report["se_ratio_percent"].get<double>(), targetSe, s.lobes, next);
    std::fflush(stdout);
    gGrowth.active = true;
    gGrowth.secondsBefore += state.seconds;
    gGrowth.rounds.push_back({{"lobes", s.lobes},
                              {"se_ratio_percent", report["se_ratio_percent"]},
                              {"seconds", state.seconds}});
    std::vector<std::string> args = growthArguments(argc, argv, output, s, next);
    std::vector<char*> ptrs;
    for (std::string& arg : args) ptrs.push_back(arg.data());
    ptrs.push_back(nullptr);
    return cmdFit(int(args.size()), ptrs.data());
  }
  if (targetSe > 0 && !report["target_met"].get<bool>()) {
    std::fprintf(stderr,
                 "lobe: fit: the target SE ratio of %g%% was not met: %.4f%% with J = %d, Np = %d, "
                 "%s (limits: --max-lobes, --max-variates); the project was saved\n",
                 targetSe, report["se_ratio_percent"].get<double>(), s.lobes, s.variates,
                 toString(s.parameterization).c_str());
    return 1;
  }
  return 0;
}

int cmdEval(int argc, char** argv) {
  Args a(argc, argv, 2, {"--json"}, {"--against", "--baseline", "--bytes", "--backend"});
  const std::string path = a.onlyPositional("PROJECT");
  const Project project = loadProject(path);
  const std::string input = a.get("--against", project.input);
  const auto source = io::openInput(input);
  TexelStore finest = io::inputStore(*source);
  if (finest.width() != project.width || finest.height() != project.height)
    throw InputError(input + ": " + std::to_string(finest.width()) + "x" +
                     std::to_string(finest.height()) + " texels, but " + path + " was fitted on " +
                     std::to_string(project.width) + "x" + std::to_string(project.height));
  const auto [lo, hi] = finest.valueRange();
  const double inputMax = std::max(std::abs(double(lo)), std::abs(double(hi)));
  const ParameterLayout L = project.settings.layout();
  std::string glRenderer;
  const std::unique_ptr<GradientBackend> backendOwner =
      makeBackend("eval", a.get("--backend", "cpu"), glRenderer);
  GradientBackend& backend = *backendOwner;
  const metrics::ErrorSums sums = levelErrorSums(
      finest, project.settings, quantiseToHalf(L, project.params), backend, inputMax);
  const std::size_t bytesParams = metrics::parameterBytes(finest.texelCount(), L.J, L.Np);
  json r;
  r["se_ratio_percent"] = metrics::seRatioPercent(sums);
  r["psnr_db"] = metrics::psnrDb(sums);
  r["bytes_params"] = bytesParams;
  r["bytes_raw"] = finest.dataBytes();
  r["compression_ratio"] = metrics::compressionRatio(finest.dataBytes(), bytesParams);
  r["lobes"] = project.settings.lobes;
  r["variates"] = project.settings.variates;
  r["parameterization"] = toString(project.settings.parameterization);
  r["fit_seconds"] = project.report.value("fit_seconds", 0.0);
  // Per level: the error of each level's parameters against that pyramid level.
  json levels = json::array();
  const json fitted = project.report.value("levels", json::array());
  if (!project.levels.empty()) {
    const Pyramid pyramid = Pyramid::build(TexelStore::open(finest.path()));
    if (pyramid.levelCount() != int(project.levels.size()) + 1)
      throw InputError(path + ": has " + std::to_string(project.levels.size() + 1) +
                       " levels, the input's pyramid " + std::to_string(pyramid.levelCount()));
    for (int i = 0; i < pyramid.levelCount(); ++i) {
      const std::vector<double>& p =
          i + 1 < pyramid.levelCount() ? project.levels[std::size_t(i)].params : project.params;
      const metrics::ErrorSums e = levelErrorSums(pyramid.level(i), project.settings,
                                                  quantiseToHalf(L, p), backend, inputMax);
      json l = {{"level", i},
                {"width", pyramid.level(i).width()},
                {"height", pyramid.level(i).height()},
                {"se_ratio_percent", metrics::seRatioPercent(e)}};
      if (std::size_t(i) < fitted.size()) {
        l["seconds"] = fitted[std::size_t(i)].value("seconds", 0.0);
        l["passes"] = fitted[std::size_t(i)].value("passes", 0);
      }
      levels.push_back(l);
    }
  } else {
    levels = fitted;
  }
  r["levels"] = levels;
  r["trace"] = project.report.value("trace", json::array());
  r["backend"] = project.report.value("backend", "cpu");
  r["threads"] = project.report.value("threads", 0);
  r["seed"] = project.settings.seed;
  r["version"] = LOBE_VERSION;
  if (a.has("--baseline")) {
    // "pca", "tensor" or "pca,tensor": each at the fit's bytes (or --bytes), measured alike.
    const std::string list = a.get("--baseline");
    std::vector<std::string> methods;
    for (std::size_t pos = 0; pos <= list.size();) {
      const std::size_t comma = std::min(list.find(',', pos), list.size());
      methods.push_back(list.substr(pos, comma - pos));
      if (methods.back() != "pca" && methods.back() != "tensor")
        throw InputError("eval: --baseline takes pca, tensor or pca,tensor, got '" + list + "'");
      pos = comma + 1;
    }
    const Btf btf = finest.load();
    const std::size_t bytes = a.has("--bytes") ? std::size_t(a.integer("--bytes", 0, 1, 1L << 50))
                                               : r["bytes_params"].get<std::size_t>();
    json baselines = json::array();
    for (const std::string& method : methods) {
      const auto start = std::chrono::steady_clock::now();
      json b;
      if (method == "pca") {
        const int C = baseline::pcaComponentsForBytes(btf.texelCount(), btf.pairCount(), bytes);
        const baseline::PcaResult pca = baseline::evaluatePca(btf, C);
        b = {{"method", "pca"},       {"components", pca.components},
             {"bytes", pca.bytes},    {"se_ratio_percent", pca.seRatioPercent},
             {"psnr_db", pca.psnrDb}, {"compression_ratio", pca.compressionRatio}};
      } else {
        const baseline::TensorResult t = baseline::evaluateTensorForBytes(btf, bytes);
        b = {{"method", "tensor"},
             {"ranks",
              {{"views", t.ranks.view},
               {"lights", t.ranks.light},
               {"colours", t.ranks.colour},
               {"texels", t.ranks.texel}}},
             {"bytes", t.bytes},
             {"se_ratio_percent", t.seRatioPercent},
             {"psnr_db", t.psnrDb},
             {"compression_ratio", t.compressionRatio}};
      }
      b["budget_bytes"] = bytes;
      b["seconds"] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      b["fit_seconds"] = b["seconds"];  // makes the entry a one-point report for `lobe report`
      baselines.push_back(b);
    }
    r["baseline"] = baselines.front();  // the first one, the key's meaning before `baselines`
    r["baselines"] = baselines;
  }
  if (a.has("--json")) {
    std::printf("%s\n", r.dump(2).c_str());
  } else {
    std::printf("SE ratio %.4f%%  PSNR %.2f dB  compression %.1f:1\n",
                r["se_ratio_percent"].get<double>(), r["psnr_db"].get<double>(),
                r["compression_ratio"].get<double>());
    for (const auto& l : levels)
      std::printf("  level %d (%dx%d): SE ratio %.4f%%\n", l.value("level", 0), l.value("width", 0),
                  l.value("height", 0), l.value("se_ratio_percent", 0.0));
    for (const json& b : r.value("baselines", json::array())) {
      const std::string what =
          b["method"] == "pca"
              ? "PCA (" + std::to_string(b["components"].get<int>()) + " components"
              : "Tucker (ranks " + std::to_string(b["ranks"]["views"].get<int>()) + "x" +
                    std::to_string(b["ranks"]["lights"].get<int>()) + "x" +
                    std::to_string(b["ranks"]["colours"].get<int>()) + "x" +
                    std::to_string(b["ranks"]["texels"].get<int>());
      std::printf("%s, %zu bytes): SE ratio %.4f%%  compression %.1f:1  %.1f s\n", what.c_str(),
                  b["bytes"].get<std::size_t>(), b["se_ratio_percent"].get<double>(),
                  b["compression_ratio"].get<double>(), b["seconds"].get<double>());
    }
  }
  return 0;
}

}  // namespace

int run(int argc, char** argv) {
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "sample") return cmdSample(argc, argv);
    if (cmd == "info") return cmdInfo(argc, argv);
    if (cmd == "slice") return cmdSlice(argc, argv);
    if (cmd == "fit") return cmdFit(argc, argv);
    if (cmd == "eval") return cmdEval(argc, argv);
    if (cmd == "report") return cmdReport(argc, argv);
    if (cmd == "render") return cmdRender(argc, argv);
    if (cmd == "export") return cmdExport(argc, argv);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (cmd == "--version") {
      std::printf("lobe %s\n", LOBE_VERSION);
      return 0;
    }
    throw InputError("unknown command '" + cmd + "' (try lobe --help)");
  } catch (const InputError& e) {
    std::fprintf(stderr, "lobe: %s\n", e.what());
    return 2;
  } catch (const WorkError& e) {
    std::fprintf(stderr, "lobe: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lobe: %s: %s\n", cmd.c_str(), e.what());
    return 1;
  }
}

}  // namespace lobe::cli
