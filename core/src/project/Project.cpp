#include "lobe/project/Project.h"

#include <Imath/half.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "lobe/btf/Btf.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/project/Container.h"
#include "lobe/project/StoredParameters.h"
#include "lobe/util/Error.h"

namespace lobe {

void saveProject(const std::string& path, const Project& p) {
  Container c;
  nlohmann::json& j = c.meta;
  j["format"] = "lobe-project";
  j["version"] = Project::kVersion;
  j["input"] = p.input;
  j["width"] = p.width;
  j["height"] = p.height;
  j["lobes"] = p.settings.lobes;
  j["variates"] = p.settings.variates;
  j["parameterization"] = toString(p.settings.parameterization);
  j["seed"] = p.settings.seed;
  j["editable"] = p.settings.editable;
  j["lambda_min"] = p.settings.lambdaMin;
  j["lambda_max"] = p.settings.lambdaMax;
  j["hierarchy"] = p.hierarchy;
  j["layout"] = "mu[J][3] xi[J][Np][3] lambda[J][Np] alpha[Np][2] per texel, texel-major";
  j["levels"] = nlohmann::json::array();
  for (const ProjectLevel& l : p.levels) {
    j["levels"].push_back({{"width", l.width}, {"height", l.height}});
    c.blocks.emplace_back("level" + std::to_string(j["levels"].size() - 1), l.params);
  }
  c.blocks.emplace_back("params", p.params);
  j["report"] = p.report;
  j["history"] = p.history;
  // Optional, so projects without them stay byte-compatible with older readers.
  if (!p.studio.empty()) j["studio"] = p.studio;
  if (!p.errorMap.empty()) c.blocks.emplace_back("error_map", p.errorMap);
  writeContainer(path, c);
}

namespace {

void readSettings(const nlohmann::json& j, Project& p) {
  p.input = j.at("input").get<std::string>();
  p.width = j.at("width").get<int>();
  p.height = j.at("height").get<int>();
  p.settings.lobes = j.at("lobes").get<int>();
  p.settings.variates = j.at("variates").get<int>();
  p.settings.parameterization = parseParameterization(j.at("parameterization").get<std::string>());
  p.settings.seed = j.value("seed", std::uint64_t(1));
  // Projects written before these keys were fitted unconstrained, within the
  // bounds of the time (FitSettings' defaults).
  p.settings.editable = j.value("editable", false);
  p.settings.lambdaMin = j.value("lambda_min", p.settings.lambdaMin);
  p.settings.lambdaMax = j.value("lambda_max", p.settings.lambdaMax);
  p.report = j.value("report", nlohmann::json::object());
  p.hierarchy = j.value("hierarchy", nlohmann::json::object());
  p.history = j.value("history", nlohmann::json::array());
  p.studio = j.value("studio", nlohmann::json::object());
}

void checkCount(const std::string& path, const char* what, std::size_t got, int w, int h,
                const ParameterLayout& L) {
  const std::size_t expected = std::size_t(w) * std::size_t(h) * std::size_t(L.size());
  if (w <= 0 || h <= 0 || got != expected)
    throw InputError(path + ": " + what + " holds " + std::to_string(got) +
                     " parameters, expected " + std::to_string(expected));
}

}  // namespace

Project loadProject(const std::string& path) {
  Project p;
  if (looksLikeContainer(path)) {
    const Container c = readContainer(path);
    const nlohmann::json& j = c.meta;
    if (j.value("format", "") != "lobe-project")
      throw InputError(path + ": not a lobe project (it is a " + j.value("format", "?") + ")");
    try {
      readSettings(j, p);
      const auto& levels = j.value("levels", nlohmann::json::array());
      for (std::size_t i = 0; i < levels.size(); ++i) {
        ProjectLevel l;
        l.width = levels[i].at("width").get<int>();
        l.height = levels[i].at("height").get<int>();
        const auto* b = c.block("level" + std::to_string(i));
        if (!b) throw InputError(path + ": level " + std::to_string(i) + " is missing");
        l.params = *b;
        checkCount(path, "a level", l.params.size(), l.width, l.height, p.settings.layout());
        p.levels.push_back(std::move(l));
      }
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path + ": malformed project (" + std::string(e.what()) + ")");
    }
    const auto* params = c.block("params");
    if (!params) throw InputError(path + ": the parameters are missing");
    p.params = *params;
    checkCount(path, "the finest level", p.params.size(), p.width, p.height, p.settings.layout());
    if (const auto* errors = c.block("error_map")) {
      if (errors->size() != std::size_t(p.width) * std::size_t(p.height))
        throw InputError(path + ": the error map holds " + std::to_string(errors->size()) +
                         " values, expected " + std::to_string(p.width * p.height));
      p.errorMap = *errors;
    }
    return p;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open project");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not a project file (" + std::string(e.what()) + ")");
  }
  if (j.value("format", "") != "lobe-project")
    throw InputError(path + ": not a lobe project (missing format tag)");
  if (j.value("version", 0) != 1)
    throw InputError(path + ": unsupported project version " +
                     std::to_string(j.value("version", 0)));
  try {
    readSettings(j, p);
    p.params = j.at("params").get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": malformed project (" + std::string(e.what()) + ")");
  }
  checkCount(path, "the project", p.params.size(), p.width, p.height, p.settings.layout());
  return p;
}

double roundToHalf(double v) {
  if (std::isfinite(v)) v = std::clamp(v, -kHalfMax, kHalfMax);
  return double(float(Imath::half(float(v))));
}

std::vector<double> quantiseToHalf(const ParameterLayout& L, const std::vector<double>& params) {
  std::vector<double> q = params;
  const std::size_t texels = params.size() / L.size();
  for (std::size_t t = 0; t < texels; ++t) {
    double* x = q.data() + t * L.size();
    // A centre is normalised and rounded until that leaves it as it is, so that
    // rounding what was stored keeps it (the export and `lobe eval` round again).
    for (int j = 0; j < L.J; ++j)
      for (int n = 0; n < L.Np; ++n) {
        double* xi = x + L.xi(j, n);
        for (int round = 0; round < 4; ++round) {
          const double norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
          if (!(norm > 0)) break;
          bool same = true;
          for (int a = 0; a < 3; ++a) {
            const double r = roundToHalf(xi[a] / norm);
            same = same && r == xi[a];
            xi[a] = r;
          }
          if (same) break;
        }
      }
    for (int i = 0; i < L.size(); ++i) x[i] = roundToHalf(x[i]);
  }
  return q;
}

Btf reconstruct(const Btf& like, const ParameterLayout& L, const std::vector<double>& params) {
  Btf out(like.width(), like.height(), like.sampling());
  const Sampling& S = like.sampling();
  tbb::parallel_for(0, like.texelCount(), [&](int t) {
    const double* x = params.data() + std::size_t(t) * L.size();
    for (int k = 0; k < S.pairCount(); ++k) {
      const auto v = model::evaluate(L, x, S.light(k).w, S.view(k).w);
      for (int c = 0; c < 3; ++c) out.at(t, k, c) = float(v[c]);
    }
  });
  return out;
}

}  // namespace lobe
