#include "lobe/project/Project.h"

#include <Imath/half.h>
#include <tbb/parallel_for.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "lobe/btf/Btf.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/util/Error.h"

namespace lobe {

void saveProject(const std::string& path, const Project& p) {
  nlohmann::json j;
  j["format"] = "lobe-project";
  j["version"] = Project::kVersion;
  j["input"] = p.input;
  j["width"] = p.width;
  j["height"] = p.height;
  j["lobes"] = p.settings.lobes;
  j["variates"] = p.settings.variates;
  j["parameterization"] = toString(p.settings.parameterization);
  j["seed"] = p.settings.seed;
  j["layout"] = "mu[J][3] xi[J][Np][3] lambda[J][Np] alpha[Np][2] per texel, texel-major";
  j["params"] = p.params;
  j["report"] = p.report;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw WorkError(path + ": cannot write (" + std::strerror(errno) + ")");
    out << j.dump();
    out.flush();
    if (!out) throw WorkError(path + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw WorkError(path + ": cannot replace (" + ec.message() + ")");
}

Project loadProject(const std::string& path) {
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
  if (j.value("version", 0) != Project::kVersion)
    throw InputError(path + ": unsupported project version " +
                     std::to_string(j.value("version", 0)));
  Project p;
  try {
    p.input = j.at("input").get<std::string>();
    p.width = j.at("width").get<int>();
    p.height = j.at("height").get<int>();
    p.settings.lobes = j.at("lobes").get<int>();
    p.settings.variates = j.at("variates").get<int>();
    p.settings.parameterization =
        parseParameterization(j.at("parameterization").get<std::string>());
    p.settings.seed = j.value("seed", std::uint64_t(1));
    p.params = j.at("params").get<std::vector<double>>();
    p.report = j.value("report", nlohmann::json::object());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": malformed project (" + std::string(e.what()) + ")");
  }
  const std::size_t expected =
      std::size_t(p.width) * p.height * std::size_t(p.settings.layout().size());
  if (p.width <= 0 || p.height <= 0 || p.params.size() != expected)
    throw InputError(path + ": parameter count " + std::to_string(p.params.size()) +
                     " does not match " + std::to_string(expected));
  return p;
}

std::vector<double> quantiseToHalf(const ParameterLayout& L, const std::vector<double>& params) {
  std::vector<double> q = params;
  const std::size_t texels = params.size() / L.size();
  for (std::size_t t = 0; t < texels; ++t) {
    double* x = q.data() + t * L.size();
    for (int j = 0; j < L.J; ++j)
      for (int n = 0; n < L.Np; ++n) {
        double* xi = x + L.xi(j, n);
        const double norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
        if (norm > 0)
          for (int a = 0; a < 3; ++a) xi[a] /= norm;
      }
    for (int i = 0; i < L.size(); ++i) x[i] = double(float(Imath::half(float(x[i]))));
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
