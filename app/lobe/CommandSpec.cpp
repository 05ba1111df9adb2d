#include "CommandSpec.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "lobe/fit/FitSettings.h"
#include "lobe/fit/HierarchicalFitter.h"
#include "lobe/fit/ModelSelection.h"
#include "lobe/fit/Smoothness.h"

namespace lobe::cli {
namespace {

// A number as the help prints it: "8", "0.002".
std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A default value as the help prints it: " (8)", " (0.002)".
std::string dflt(double v) {
  return " (" + number(v) + ")";
}

std::string smoothDefault() {
  const SmoothnessWeights w;
  std::string s = " (";
  for (std::size_t i = 0; i < w.beta.size(); ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%g", i ? "," : "", w.beta[i]);
    s += buf;
  }
  return s + ")";
}

const char* kInputNote =
    "INPUT: an image folder (UBO2003, UTIA, ATRIUM), a UBO2014 .btf, a native store (.lbtf),\n"
    "       a folder holding one .lbtf or .btf (what `lobe sample -o DIR` writes), or\n"
    "       @default (the embedded sample) / @MATERIAL[:SIZE]\n";

std::vector<CommandSpec> makeSpecs() {
  const FitSettings f;
  const HierarchySettings h;
  const SelectionLimits m;
  std::vector<CommandSpec> c;

  c.push_back({"sample",
               "-o DIR [options]",
               "Writes a synthetic BTF of a generator material in one of the input layouts.",
               OptionSyntax::LongOrShort,
               {
                   {"-o", "DIR", "the folder (or .lbtf/.btf file) to write (required)"},
                   {"--layout", "LAYOUT", "ubo2003, utia, atrium, btf or native (native)",
                    "ubo2003 utia atrium btf native"},
                   {"--size", "N", "texels per side (32)"},
                   {"--material", "NAME", "default, fabric, black, hdr, tiles or studs (default)",
                    "default fabric black hdr tiles studs"},
                   {"--seed", "S", "the generator's seed (1)"},
                   {"--image", "EXT", "image format of a folder layout: jpg, png, exr or hdr",
                    "jpg png exr hdr"},
                   {"--components", "K", "DFMF components of the btf layout (32)"},
                   {"--perturb", "P",
                    "multiply each value by 1 + u 1.2e-7, u uniform in [-1, 1) from seed P (0: "
                    "none)"},
               }});
  c.push_back({"info",
               "INPUT [--json]",
               "Prints the size, sampling and value range of an input.",
               OptionSyntax::LongOrShort,
               {{"--json", "", "as JSON"}},
               kInputNote});
  c.push_back({"slice",
               "INPUT --light T,P --view T,P -o IMAGE",
               "Writes the measured image of the nearest light and view pair.",
               OptionSyntax::LongOrShort,
               {
                   {"--light", "T,P", "light direction, theta,phi in degrees (required)"},
                   {"--view", "T,P", "view direction, theta,phi in degrees (required)"},
                   {"-o", "IMAGE", "the image to write: .exr, .png or .hdr (required)"},
               },
               kInputNote});
  c.push_back(
      {"fit",
       "INPUT -o PROJECT [options]",
       "Fits every texel with J lobes of Np-variate spherical Gaussians and writes the project.",
       OptionSyntax::LongOrShort,
       {
           {"-o", "PROJECT", "the project file to write (required)"},
           {"--lobes", "J", "lobes per texel" + dflt(f.lobes)},
           {"--variates", "Np", "variates per lobe" + dflt(f.variates)},
           {"--param", "P", "parameterization: optimized or fixed (optimized)", "optimized fixed"},
           {"--smooth", "MU,XI,LAMBDA,LX,ALPHA", "smoothness weights, Eq. (15)" + smoothDefault()},
           {"--no-hierarchy", "", "fit every texel on its own, without levels or smoothness"},
           {"--passes", "N", "passes per coarse level" + dflt(h.maxPasses)},
           {"--finest-passes", "N",
            "passes at the finest level, 0 = --passes" + dflt(h.finestPasses)},
           {"--fine-iterations", "N",
            "joint L-BFGS-B iterations per texel on the large levels, x J/8 above J = 8" +
                dflt(h.fineEffort.jointIterations)},
           {"--fine-lm-iterations", "N",
            "Levenberg-Marquardt iterations per texel on the large levels" +
                dflt(h.fineEffort.lmIterations)},
           {"--polish", "FRACTION",
            "Levenberg-Marquardt end game for the fraction of each level with the largest error" +
                dflt(h.polishFraction)},
           {"--polish-iterations", "N", "iterations of that polish" + dflt(h.polishIterations)},
           {"--polish-stride", "S",
            "its Hessian from every S-th light-view pair" + dflt(h.polishHessianStride)},
           {"--rescue", "FRACTION",
            "refit the worst fraction from the texel's own initial guess" + dflt(h.rescueFraction)},
           {"--no-align", "", "do not permute a rescued texel's lobes into its neighbours' order"},
           {"--lambda-min", "L", "the lower bandwidth bound" + dflt(f.lambdaMin)},
           {"--editable", "",
            "physical, readable lobes: mu >= 0, bandwidths >= " +
                number(FitSettings::kEditableLambdaFloor) +
                ", centres with z >= 0, lobes ordered by energy"},
           {"--lambda-max", "L", "the upper bandwidth bound" + dflt(f.lambdaMax)},
           {"--resume", "", "continue from the project's checkpoint"},
           {"--from", "PROJECT", "add lobes to an earlier fit"},
           {"--backend", "B", "gradient backend: cpu, gl or auto (cpu)", "cpu gl auto"},
           {"--threads", "N", "worker threads, 0 = all cores (0)"},
           {"--seed", "S", "seed of the random restarts" + dflt(double(f.seed))},
           {"--time-limit", "SEC", "stop after SEC seconds of fitting, exit 1 (none)"},
           {"--target-se", "PERCENT",
            "the SE ratio to reach (without --lobes: J, Np and parameterization by trial fits)"},
           {"--max-lobes", "J", "largest J that --target-se tries" + dflt(m.maxLobes)},
           {"--max-variates", "Np", "largest Np that --target-se tries" + dflt(m.maxVariates)},
           {"--report", "FILE", "write the report JSON (error against time, levels, settings)"},
           {"--checkpoint-seconds", "SEC", "seconds between checkpoints (60)"},
           {"--band-texels", "N",
            "texels whose data is in memory at once" + dflt(double(h.bandTexels))},
           {"--mu", "M", "the mu solve: exact or lbfgsb (exact)", "exact lbfgsb"},
           {"--growth", "G", "lobes all at once or incremental (all)", "all incremental"},
           {"--init", "I", "initial guess: greedy or paper (greedy)", "greedy paper"},
           {"--rounds", "N", "alternation rounds of the per-texel fit" + dflt(f.maxRounds)},
           {"--joint-iterations", "N",
            "joint L-BFGS-B iterations of the per-texel fit" + dflt(f.jointIterations)},
           {"--lm-iterations", "N",
            "Levenberg-Marquardt iterations of the per-texel fit" + dflt(f.lmIterations)},
           {"--replace-passes", "N", "worst-lobe replacement passes" + dflt(f.replacementPasses)},
       },
       kInputNote});
  c.push_back({"eval",
               "PROJECT [options]",
               "Measures a project against its input, beside baselines at equal bytes.",
               OptionSyntax::LongOrShort,
               {
                   {"--against", "INPUT", "measure against this input (the project's own)"},
                   {"--json", "", "as JSON"},
                   {"--baseline", "LIST", "pca, tensor or pca,tensor: baselines at equal bytes",
                    "pca tensor pca,tensor"},
                   {"--bytes", "N", "the baselines' bytes (the project's)"},
                   {"--backend", "B", "evaluation backend: cpu, gl or auto (cpu)", "cpu gl auto"},
               }});
  c.push_back({"report",
               "REPORT.json [REPORT2.json ...] -o PLOT.svg|PLOT.png [options]",
               "Plots the error against time of one or more fit reports.",
               OptionSyntax::AnyDash,
               {
                   {"-o", "PLOT", "the plot to write: .svg or .png (required)"},
                   {"--title", "T", "the plot's title"},
                   {"--labels", "A,B,...", "one legend label per report (the file names)"},
                   {"--width", "PX", "image width (960)"},
                   {"--height", "PX", "image height (600)"},
               }});
  c.push_back({"render",
               "PROJECT (--light T,P --view T,P | --scene SCENE.json) -o IMAGE [options]",
               "Renders a texture-space slice or a scene of a fitted project.",
               OptionSyntax::NotDigit,
               {
                   {"-o", "IMAGE", "the image to write (required)"},
                   {"--light", "T,P", "slice: light direction, theta,phi in degrees"},
                   {"--view", "T,P", "slice: view direction, theta,phi in degrees"},
                   {"--scene", "SCENE.json", "a scene: camera, mesh, lights"},
                   {"--backend", "B", "gl or cpu (gl)", "gl cpu"},
                   {"--mode", "M", "filter, reconstruct, raw or fallback (filter)",
                    "filter reconstruct raw fallback"},
                   {"--level", "N", "the hierarchy level to render (the finest)"},
                   {"--size", "WxH", "image size (the texture's)"},
                   {"--input", "INPUT", "the measured data of --mode raw (the project's)"},
                   {"--synthesize", "WxH",
                    "a surface of W x H sample texels through the synthesized coordinate map S "
                    "(section 6.3); a slice is one pixel per texel"},
                   {"--seed", "S", "the seed of --synthesize (1)"},
                   {"--tile", "WxH", "the same surface with the sample tiled (the baseline)"},
               }});
  c.push_back({"export",
               "PROJECT --preset PRESET -o DIR [options]",
               "Writes parameter textures, shaders and a manifest for an engine.",
               OptionSyntax::LongOrShort,
               {
                   {"--preset", "PRESET", "exr, gltf, unity, unreal or godot (required)",
                    "exr gltf unity unreal godot"},
                   {"-o", "DIR", "the folder to write (required)"},
                   {"--scene", "SCENE.json", "the scene profile: what the export may leave out"},
                   {"--input", "INPUT", "the input for the error figures, or none (the project's)"},
                   {"--json", "", "print the manifest as JSON"},
               }});
  c.push_back({"completion",
               "bash",
               "Prints the bash completion script of lobe.",
               OptionSyntax::LongOrShort,
               {}});
  return c;
}

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

const std::vector<CommandSpec>& commandSpecs() {
  static const std::vector<CommandSpec> specs = makeSpecs();
  return specs;
}

const CommandSpec* findCommand(const std::string& name) {
  for (const CommandSpec& c : commandSpecs())
    if (c.name == name) return &c;
  return nullptr;
}

std::string overviewHelp() {
  std::ostringstream s;
  s << "usage: lobe <command> [options]   (lobe <command> --help for its options)\n";
  for (const CommandSpec& c : commandSpecs()) {
    char buf[512];
    std::snprintf(buf, sizeof buf, "  %-11s %s\n", c.name.c_str(), c.summary.c_str());
    s << buf;
  }
  s << "  --version   the version\n";
  s << kInputNote;
  return s.str();
}

std::string commandHelp(const CommandSpec& command) {
  std::ostringstream s;
  s << "usage: lobe " << command.name << " " << command.synopsis << "\n\n"
    << command.summary << "\n\noptions:\n";
  std::vector<OptionSpec> options = command.options;
  options.push_back({"--help", "", "this help"});
  for (const OptionSpec& o : options) {
    const std::string left = o.name + (o.value.empty() ? "" : " " + o.value);
    char buf[512];
    if (left.size() <= 26)
      std::snprintf(buf, sizeof buf, "  %-26s %s\n", left.c_str(), o.help.c_str());
    else
      std::snprintf(buf, sizeof buf, "  %s\n  %-26s %s\n", left.c_str(), "", o.help.c_str());
    s << buf;
  }
  if (!command.note.empty()) s << "\n" << command.note;
  return s.str();
}

std::string closestOption(const CommandSpec& command, const std::string& word) {
  std::string best;
  std::size_t bestDistance = 0;
  for (const OptionSpec& o : command.options) {
    const std::size_t d = editDistance(word, o.name);
    if (best.empty() || d < bestDistance) {
      best = o.name;
      bestDistance = d;
    }
  }
  // A typo changes a few characters; beyond that the suggestion would be noise.
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  return bestDistance <= limit ? best : "";
}

std::string bashCompletion() {
  std::ostringstream s;
  s << "# bash completion for lobe, printed by `lobe completion bash`\n"
       "_lobe() {\n"
       "  local cur prev cmd\n"
       "  cur=\"${COMP_WORDS[COMP_CWORD]}\"\n"
       "  prev=\"${COMP_WORDS[COMP_CWORD-1]}\"\n"
       "  cmd=\"${COMP_WORDS[1]}\"\n"
       "  if [ \"$COMP_CWORD\" -eq 1 ]; then\n"
       "    COMPREPLY=($(compgen -W \"";
  for (const CommandSpec& c : commandSpecs()) s << c.name << " ";
  s << "--help --version\" -- \"$cur\"))\n"
       "    return\n"
       "  fi\n"
       "  case \"$cmd\" in\n";
  for (const CommandSpec& c : commandSpecs()) {
    s << "    " << c.name << ")\n      case \"$prev\" in\n";
    std::string flags;
    for (const OptionSpec& o : c.options) {
      flags += o.name + " ";
      if (o.value.empty()) continue;
      s << "        " << o.name << ") ";
      if (o.choices.empty())
        s << "COMPREPLY=($(compgen -f -- \"$cur\")) ;;\n";
      else
        s << "COMPREPLY=($(compgen -W \"" << o.choices << "\" -- \"$cur\")) ;;\n";
    }
    s << "        *)\n"
         "          if [[ \"$cur\" == -* ]]; then\n"
         "            COMPREPLY=($(compgen -W \""
      << flags
      << "--help\" -- \"$cur\"))\n"
         "          else\n"
         "            COMPREPLY=($(compgen -f -- \"$cur\"))\n"
         "          fi ;;\n"
         "      esac ;;\n";
  }
  s << "  esac\n"
       "}\n"
       "complete -o filenames -F _lobe lobe\n";
  return s.str();
}

}  // namespace lobe::cli
