// The `lobe` subcommands of docs CLI.md. Every expected failure arrives here as
// InputError (exit 2) or WorkError (exit 1) and leaves as one line on stderr.

#include "Cli.h"

#include <tbb/global_control.h>
#include <unistd.h>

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
#include <vector>

#include "lobe/baseline/PcaBaseline.h"
#include "lobe/btf/Btf.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/io/FolderLayouts.h"
#include "lobe/io/NativeStore.h"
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
    "  sample -o DIR [--layout ubo2003|utia|native] [--size N] [--material NAME] [--seed S]\n"
    "  info INPUT [--json]\n"
    "  fit INPUT -o PROJECT [--lobes J] [--variates Np] [--param optimized|fixed]\n"
    "      [--threads N] [--seed S] [--time-limit SEC] [--target-se PERCENT] [--report FILE]\n"
    "      [--mu exact|lbfgsb] [--growth all|incremental] [--rounds N] [--joint-iterations N]\n"
    "      [--lm-iterations N] [--replace-passes N] [--init greedy|paper]\n"
    "  eval PROJECT [--against INPUT] [--json] [--baseline pca]\n"
    "INPUT: a native store (.lbtf), or @default (the embedded sample) / @MATERIAL[:SIZE]\n";

// A tiny option parser: positional arguments and --flag [value].
class Args {
 public:
  Args(int argc, char** argv, int first, const std::vector<std::string>& flags,
       const std::vector<std::string>& valued) {
    for (int i = first; i < argc; ++i) {
      const std::string a = argv[i];
      if (a.rfind("--", 0) == 0 || (a.size() == 2 && a[0] == '-' && !std::isdigit(a[1]))) {
        if (std::find(flags.begin(), flags.end(), a) != flags.end()) {
          options_[a] = "";
        } else if (std::find(valued.begin(), valued.end(), a) != valued.end()) {
          if (i + 1 >= argc) throw InputError("option " + a + " needs a value");
          options_[a] = argv[++i];
        } else {
          throw InputError("unknown option " + a);
        }
      } else {
        positional_.push_back(a);
      }
    }
  }
  bool has(const std::string& k) const { return options_.count(k) > 0; }
  std::string get(const std::string& k, const std::string& def = "") const {
    auto it = options_.find(k);
    return it == options_.end() ? def : it->second;
  }
  long integer(const std::string& k, long def, long lo, long hi) const {
    if (!has(k)) return def;
    const std::string v = get(k);
    char* end = nullptr;
    const long r = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end || r < lo || r > hi)
      throw InputError("option " + k + " expects an integer in " + std::to_string(lo) + ".." +
                       std::to_string(hi) + ", got '" + v + "'");
    return r;
  }
  double number(const std::string& k, double def) const {
    if (!has(k)) return def;
    const std::string v = get(k);
    char* end = nullptr;
    const double r = std::strtod(v.c_str(), &end);
    if (v.empty() || *end || !std::isfinite(r) || r < 0)
      throw InputError("option " + k + " expects a non-negative number, got '" + v + "'");
    return r;
  }
  const std::vector<std::string>& positional() const { return positional_; }
  std::string onlyPositional(const char* what) const {
    if (positional_.size() != 1) throw InputError(std::string("expected one ") + what);
    return positional_[0];
  }

 private:
  std::map<std::string, std::string> options_;
  std::vector<std::string> positional_;
};

// @default, or @NAME[:SIZE] for the generator's materials; else a native store.
Btf openInput(const std::string& input) {
  if (!input.empty() && input[0] == '@') {
    synth::MaterialSpec spec;
    std::string name = input.substr(1);
    const auto colon = name.find(':');
    if (colon != std::string::npos) {
      const std::string size = name.substr(colon + 1);
      char* end = nullptr;
      const long n = std::strtol(size.c_str(), &end, 10);
      if (size.empty() || *end || n < 1 || n > 4096)
        throw InputError(input + ": size must be an integer in 1..4096");
      spec.width = spec.height = int(n);
      name = name.substr(0, colon);
    }
    const auto names = synth::materialNames();
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InputError(input + ": unknown material (known: " + list + ")");
    }
    spec.name = name;
    Btf btf = synth::generate(spec);
    btf.name = input;
    return btf;
  }
  std::error_code ec;
  if (!std::filesystem::exists(input, ec)) throw InputError(input + ": no such file or directory");
  if (std::filesystem::is_directory(input, ec))
    throw InputError(input +
                     ": image-folder inputs (UBO2003, UTIA, ATRIUM) are not readable yet; "
                     "use a native store (.lbtf) or @default");
  if (!io::looksLikeNative(input))
    throw InputError(input + ": not a recognised BTF (expected a native LOBEBTF1 store)");
  Btf btf = io::readNative(input);
  btf.name = input;
  return btf;
}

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

// Error of fitted parameters (stored as half floats) against btf.
json errorReport(const Btf& btf, const FitSettings& settings, const std::vector<double>& params) {
  const ParameterLayout L = settings.layout();
  const Btf approx = reconstruct(btf, L, quantiseToHalf(L, params));
  const metrics::ErrorSums sums = metrics::compare(btf, approx);
  const std::size_t bytesParams = metrics::parameterBytes(btf.texelCount(), L.J, L.Np);
  json r;
  r["se_ratio_percent"] = metrics::seRatioPercent(sums);
  r["psnr_db"] = metrics::psnrDb(sums);
  r["bytes_params"] = bytesParams;
  r["bytes_raw"] = btf.rawBytesHalf();
  r["compression_ratio"] = metrics::compressionRatio(btf.rawBytesHalf(), bytesParams);
  return r;
}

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
  Args a(argc, argv, 2, {}, {"-o", "--layout", "--size", "--material", "--seed"});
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
  const Btf btf = synth::generate(spec);
  if (layout == "native") {
    std::filesystem::path p(out);
    if (p.extension() != ".lbtf") {
      std::filesystem::create_directories(p);
      p /= "btf.lbtf";
    }
    io::writeNative(p.string(), btf);
    std::printf("%s\n", p.string().c_str());
  } else if (layout == "ubo2003") {
    io::writeFolder(out, btf, io::FolderLayout::Ubo2003, "png");
  } else if (layout == "utia") {
    io::writeFolder(out, btf, io::FolderLayout::Utia, "png");
  } else {
    throw InputError("sample: --layout must be ubo2003, utia or native, got '" + layout + "'");
  }
  return 0;
}

int cmdInfo(int argc, char** argv) {
  Args a(argc, argv, 2, {"--json"}, {});
  const std::string input = a.onlyPositional("INPUT");
  const Btf btf = openInput(input);
  const auto [mn, mx] = std::minmax_element(btf.data().begin(), btf.data().end());
  json j;
  j["format"] = input[0] == '@' ? "synthetic" : "native";
  j["width"] = btf.width();
  j["height"] = btf.height();
  j["views"] = btf.sampling().viewCount();
  j["lights"] = btf.sampling().lightCount();
  j["pairs"] = btf.pairCount();
  j["channels"] = Btf::kChannels;
  j["min"] = btf.data().empty() ? 0.0 : double(*mn);
  j["max"] = btf.data().empty() ? 0.0 : double(*mx);
  j["bytes"] = btf.rawBytesHalf();
  if (a.has("--json")) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    for (auto& [k, v] : j.items()) std::printf("%-9s %s\n", k.c_str(), v.dump().c_str());
  }
  return 0;
}

int cmdFit(int argc, char** argv) {
  Args a(argc, argv, 2, {"--resume", "--no-hierarchy"},
         {"-o", "--lobes", "--variates", "--param", "--smooth", "--backend", "--threads", "--seed",
          "--time-limit", "--target-se", "--report", "--mu", "--growth", "--rounds",
          "--joint-iterations", "--lm-iterations", "--replace-passes", "--init"});
  const std::string input = a.onlyPositional("INPUT");
  if (!a.has("-o")) throw InputError("fit: -o PROJECT is required");
  if (a.has("--smooth") || a.has("--resume"))
    throw InputError(
        "fit: --smooth and --resume belong to hierarchical fitting, not available yet");
  const std::string backendName = a.get("--backend", "cpu");
  if (backendName != "cpu")
    throw InputError("fit: --backend " + backendName + " is not available in this build (use cpu)");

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
  const std::string init = a.get("--init", "greedy");
  if (init != "greedy" && init != "paper") throw InputError("fit: --init must be greedy or paper");
  s.initialGuess = init == "paper" ? InitialGuessMethod::Paper : InitialGuessMethod::Greedy;
  s.validate();
  const int threads = int(a.integer("--threads", 0, 0, 1024));
  const double timeLimit = a.number("--time-limit", 0.0);
  const double targetSe = a.number("--target-se", 0.0);
  std::optional<tbb::global_control> control;
  if (threads > 0) control.emplace(tbb::global_control::max_allowed_parallelism, threads);
  const int usedThreads =
      int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));

  const Btf btf = openInput(input);
  CpuGradientBackend backend;
  TexelFitter fitter(backend, btf, s);
  std::vector<int> texels(btf.texelCount());
  std::iota(texels.begin(), texels.end(), 0);

  json trace = json::array();
  Progress progress;
  bool hitTimeLimit = false, reachedTarget = false;
  double lastSe = 100.0;
  FitObserver observer;
  observer.progress = [&](const FitStatus& st) {
    trace.push_back({{"t", st.seconds}, {"se_ratio_percent", st.seRatioPercent}, {"level", 0}});
    lastSe = st.seRatioPercent;
    progress.update(st);
    if (timeLimit > 0 && st.seconds >= timeLimit) hitTimeLimit = true;
    // The target is judged at the final J only (intermediate J cannot meet it honestly).
    const bool finalJ = s.growth == LobeGrowth::AllAtOnce ||
                        st.stage.find("J=" + std::to_string(s.lobes) + ":") != std::string::npos;
    if (targetSe > 0 && st.seRatioPercent <= targetSe && finalJ) reachedTarget = true;
  };
  observer.cancelled = [&] { return hitTimeLimit || reachedTarget; };
  std::vector<double> params;
  const FitOutcome outcome = fitter.fit(texels, params, observer);
  progress.finish();

  Project project;
  project.input = input;
  project.settings = s;
  project.width = btf.width();
  project.height = btf.height();
  project.params = params;
  json report = errorReport(btf, s, params);
  report["fit_seconds"] = outcome.seconds;
  report["lobes"] = s.lobes;
  report["variates"] = s.variates;
  report["parameterization"] = toString(s.parameterization);
  report["levels"] = json::array({{{"level", 0},
                                   {"width", btf.width()},
                                   {"height", btf.height()},
                                   {"se_ratio_percent", report["se_ratio_percent"]},
                                   {"seconds", outcome.seconds},
                                   {"passes", 1}}});
  report["trace"] = trace;
  report["backend"] = backend.name();
  report["threads"] = usedThreads;
  report["seed"] = s.seed;
  report["version"] = LOBE_VERSION;
  report["evaluations"] = outcome.evaluations;
  report["abnormal_terminations"] = outcome.abnormal;
  report["stopped"] = hitTimeLimit ? "time-limit" : reachedTarget ? "target-se" : "converged";
  project.report = report;
  saveProject(a.get("-o"), project);
  if (a.has("--report")) writeJson(a.get("--report"), report);
  std::printf("SE ratio %.4f%%  PSNR %.2f dB  compression %.1f:1  %.1f s\n",
              report["se_ratio_percent"].get<double>(), report["psnr_db"].get<double>(),
              report["compression_ratio"].get<double>(), outcome.seconds);
  if (hitTimeLimit) {
    std::fprintf(stderr, "lobe: fit: stopped at the time limit of %g s (SE %.4f%%)\n", timeLimit,
                 lastSe);
    return 1;
  }
  return 0;
}

int cmdEval(int argc, char** argv) {
  Args a(argc, argv, 2, {"--json"}, {"--against", "--baseline", "--bytes"});
  const std::string path = a.onlyPositional("PROJECT");
  const Project project = loadProject(path);
  const Btf btf = openInput(a.get("--against", project.input));
  if (btf.width() != project.width || btf.height() != project.height)
    throw InputError(btf.name + ": " + std::to_string(btf.width()) + "x" +
                     std::to_string(btf.height()) + " texels, but " + path + " was fitted on " +
                     std::to_string(project.width) + "x" + std::to_string(project.height));
  json r = errorReport(btf, project.settings, project.params);
  r["lobes"] = project.settings.lobes;
  r["variates"] = project.settings.variates;
  r["parameterization"] = toString(project.settings.parameterization);
  r["fit_seconds"] = project.report.value("fit_seconds", 0.0);
  r["levels"] = project.report.value("levels", json::array());
  r["trace"] = project.report.value("trace", json::array());
  r["backend"] = project.report.value("backend", "cpu");
  r["threads"] = project.report.value("threads", 0);
  r["seed"] = project.settings.seed;
  r["version"] = LOBE_VERSION;
  if (a.has("--baseline")) {
    if (a.get("--baseline") != "pca") throw InputError("eval: --baseline supports pca");
    const std::size_t bytes = a.has("--bytes") ? std::size_t(a.integer("--bytes", 0, 1, 1L << 50))
                                               : r["bytes_params"].get<std::size_t>();
    const int C = baseline::pcaComponentsForBytes(btf.texelCount(), btf.pairCount(), bytes);
    const baseline::PcaResult pca = baseline::evaluatePca(btf, C);
    r["baseline"] = {{"method", "pca"},       {"components", pca.components},
                     {"bytes", pca.bytes},    {"se_ratio_percent", pca.seRatioPercent},
                     {"psnr_db", pca.psnrDb}, {"compression_ratio", pca.compressionRatio}};
  }
  if (a.has("--json")) {
    std::printf("%s\n", r.dump(2).c_str());
  } else {
    std::printf("SE ratio %.4f%%  PSNR %.2f dB  compression %.1f:1\n",
                r["se_ratio_percent"].get<double>(), r["psnr_db"].get<double>(),
                r["compression_ratio"].get<double>());
    if (r.contains("baseline"))
      std::printf("PCA (%d components, %zu bytes): SE ratio %.4f%%\n",
                  r["baseline"]["components"].get<int>(), r["baseline"]["bytes"].get<std::size_t>(),
                  r["baseline"]["se_ratio_percent"].get<double>());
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
    if (cmd == "fit") return cmdFit(argc, argv);
    if (cmd == "eval") return cmdEval(argc, argv);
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
