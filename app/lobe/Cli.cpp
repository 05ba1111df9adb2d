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
#include "lobe/fit/HierarchicalFitter.h"
#include "lobe/fit/ModelSelection.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/gpu/BackendChoice.h"
#include "lobe/io/FolderLayouts.h"
#include "lobe/io/ImageFile.h"
#include "lobe/io/Input.h"
#include "lobe/io/NativeStore.h"
#include "lobe/io/Ubo2014Writer.h"
#include "lobe/job/FitJob.h"
#include "lobe/metrics/Metrics.h"
#include "lobe/project/Project.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"
#include "lobe/util/Log.h"

namespace lobe::cli {
namespace {

using nlohmann::json;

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
      lineOpen_ = true;
    } else if (now - last_ > std::chrono::seconds(5)) {
      std::fprintf(stderr, "lobe: %.1fs %s %d/%d SE %.4f%%\n", s.seconds, s.stage.c_str(),
                   s.texelsDone, s.texelsTotal, s.seRatioPercent);
      last_ = now;
    }
  }
  // Ends the bar's line (once; a fit of several rounds has one bar per round).
  void finish() {
    if (lineOpen_) std::fprintf(stderr, "\n");
    lineOpen_ = false;
  }

 private:
  bool tty_;
  bool lineOpen_ = false;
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
  const Args a(argc, argv, 2, *findCommand("sample"));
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
  Btf btf = synth::generate(spec);
  synth::perturb(btf, std::uint64_t(a.integer("--perturb", 0, 0, 1L << 62)));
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
  const Args a(argc, argv, 2, *findCommand("info"));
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
  const Args a(argc, argv, 2, *findCommand("slice"));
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

// The gradient backend of --backend cpu|gl|auto (docs/CLI.md; cpu by default). gl needs an
// OpenGL 4.3 core context, made headless on this thread (which then owns it): without
// one, gl is a usage error (exit 2) that says what is missing, and auto falls back to
// cpu with a warning. `renderer` receives GL_RENDERER when the GL backend is used.
std::unique_ptr<GradientBackend> makeBackend(const std::string& command, const std::string& name,
                                             std::string& renderer) {
  gpu::BackendChoice choice = gpu::chooseBackend(name, command);
  if (!choice.fallback.empty())
    log::warning(command + ": --backend auto: " + choice.fallback + "; using the cpu backend");
  renderer = choice.glRenderer;
  return std::move(choice.backend);
}

int cmdFit(int argc, char** argv) {
  const Args a(argc, argv, 2, *findCommand("fit"));
  const std::string input = a.onlyPositional("INPUT");
  if (!a.has("-o")) throw InputError("fit: -o PROJECT is required");
  const std::string output = a.get("-o");
  std::string glRenderer;
  std::unique_ptr<GradientBackend> backendOwner =
      makeBackend("fit", a.get("--backend", "cpu"), glRenderer);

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
  s.lambdaMin = a.signedNumber("--lambda-min", s.lambdaMin);
  s.editable = a.has("--editable");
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
  const auto [lo, hi] = finest.valueRange();
  const double inputMax = std::max(std::abs(double(lo)), std::abs(double(hi)));
  const Pyramid pyramid = Pyramid::build(std::move(finest));

  FitJobSpec spec;
  spec.input = input;
  spec.inputSignature = source->signature();
  spec.settings = s;
  spec.hierarchy = h;
  spec.threads = usedThreads;
  spec.output = output;
  spec.checkpointPath = output + ".checkpoint";
  spec.checkpointSeconds = a.number("--checkpoint-seconds", 60.0);
  spec.resume = a.has("--resume");
  spec.from = a.get("--from", "");
  spec.timeLimit = timeLimit;
  spec.targetSe = targetSe;
  // --target-se without --lobes: J, Np and the parameterization come from trial
  // fits of a sample of the finest level (fit/ModelSelection.h), then J grows.
  spec.chooseModel = targetSe > 0 && !a.has("--lobes") && !a.has("--from");
  if (spec.chooseModel) {
    spec.limits.maxLobes = int(a.integer("--max-lobes", spec.limits.maxLobes, 1, 64));
    spec.limits.maxVariates = int(a.integer("--max-variates", spec.limits.maxVariates, 1, 8));
  }
  FitJob job(
      pyramid, inputMax,
      [&] {
        return FitBackend{std::move(backendOwner), glRenderer};
      },
      spec);

  Progress progress;
  FitJobEvents events;
  events.progress = [&](const HierarchyEvent& e) {
    FitStatus fs;
    fs.stage = e.stage;
    fs.texelsDone = e.texelsDone;
    fs.texelsTotal = e.texelsTotal;
    fs.seconds = e.seconds;
    fs.seRatioPercent = e.seRatioPercent;
    progress.update(fs);
  };
  events.say = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  events.resumed = [](const HierarchyState& st) {
    std::fprintf(stderr, "lobe: resuming at level %d, pass %d, band %d (%.1f s fitted)\n",
                 st.level + 1, st.pass + 1, st.band, st.seconds);
  };
  events.roundDone = [&](const Project& project, const HierarchyState& st) {
    progress.finish();
    const json& report = project.report;
    if (a.has("--report")) writeJson(a.get("--report"), report);
    std::printf("SE ratio %.4f%%  PSNR %.2f dB  compression %.1f:1  %.1f s\n",
                report["se_ratio_percent"].get<double>(), report["psnr_db"].get<double>(),
                report["compression_ratio"].get<double>(), st.seconds);
  };
  const FitJobResult r = job.run(events);
  progress.finish();

  const FitSettings& fitted = job.spec().settings;
  switch (r.end) {
    case FitJobEnd::Unreachable:
      if (a.has("--report")) writeJson(a.get("--report"), r.report);
      std::fprintf(stderr,
                   "lobe: fit: the target SE ratio of %g%% cannot be met within --max-lobes %d "
                   "and --max-variates %d: the best trial reached %.4f%% (J = %d, Np = %d), and "
                   "about %.3g%% is expected at J = %d; nothing was fitted\n",
                   targetSe, spec.limits.maxLobes, spec.limits.maxVariates,
                   r.choice->trialSeRatioPercent, fitted.lobes, fitted.variates,
                   r.choice->projectedSeRatioPercent, spec.limits.maxLobes);
      return 1;
    case FitJobEnd::Stopped:
      std::fprintf(stderr,
                   "lobe: fit: stopped %s at level %d of %d (SE %.4f%%); no project written, "
                   "continue with --resume (checkpoint %s)\n",
                   r.timeLimitHit ? "at the time limit" : "early", r.state.level + 1, r.levelCount,
                   r.lastSeRatioPercent, spec.checkpointPath.c_str());
      return 1;
    case FitJobEnd::TimeLimit:
      std::fprintf(stderr, "lobe: fit: stopped at the time limit of %g s (SE %.4f%%)\n", timeLimit,
                   r.lastSeRatioPercent);
      return 1;
    case FitJobEnd::TargetMissed:
      std::fprintf(stderr,
                   "lobe: fit: the target SE ratio of %g%% was not met: %.4f%% with J = %d, Np = "
                   "%d, %s (limits: --max-lobes, --max-variates); the project was saved\n",
                   targetSe, r.report["se_ratio_percent"].get<double>(), fitted.lobes,
                   fitted.variates, toString(fitted.parameterization).c_str());
      return 1;
    case FitJobEnd::Converged:
    case FitJobEnd::TargetReached:
      break;
  }
  return 0;
}

int cmdEval(int argc, char** argv) {
  const Args a(argc, argv, 2, *findCommand("eval"));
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

// `lobe completion bash`: the completion script, from the same option table.
int cmdCompletion(int argc, char** argv) {
  const Args a(argc, argv, 2, *findCommand("completion"), "completion: ");
  if (a.onlyPositional("shell (bash)") != "bash")
    throw InputError("completion: only bash is supported, got '" + a.positional()[0] + "'");
  std::fputs(bashCompletion().c_str(), stdout);
  return 0;
}

}  // namespace

int run(int argc, char** argv) {
  if (argc < 2) {
    std::fputs(overviewHelp().c_str(), stderr);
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
    if (cmd == "completion") return cmdCompletion(argc, argv);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::fputs(overviewHelp().c_str(), stdout);
      return 0;
    }
    if (cmd == "--version") {
      std::printf("lobe %s\n", LOBE_VERSION);
      return 0;
    }
    throw InputError("unknown command '" + cmd + "' (try lobe --help)");
  } catch (const HelpRequested& help) {
    std::fputs(help.text.c_str(), stdout);
    return 0;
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
