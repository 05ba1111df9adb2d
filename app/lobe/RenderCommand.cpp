// `lobe render PROJECT (--light T,P --view T,P | --scene SCENE.json) -o IMAGE
//   [--backend gl|cpu] [--mode filter|reconstruct|raw|fallback] [--level N] [--size WxH]
//   [--input INPUT] [--synthesize WxH [--seed S] | --tile WxH]`
//
// A texture-space slice (rho for one light and view over the whole texture, the
// fitted counterpart of `lobe slice`) or a scene rendered offscreen, written as
// .exr (linear) or .png (sRGB). Section 6.3 of the paper; gpu/MaterialRenderer.h.
//
// Scene files (JSON; every key optional, unknown keys are errors):
//   mesh     "sphere" | "plane" | "cloth"                        (sphere)
//   camera   {eye: [x,y,z], target: [x,y,z], up: [x,y,z], fov: degrees (vertical)}
//            (defaults: the origin seen from +z and a little above, 3.2 away, up
//            +y, fov 40; the plane from 55 degrees up, the cloth from 3.6 away)
//   lights   [{direction: [x,y,z]} or {elevation: deg, azimuth: deg},
//             intensity: E or [r,g,b] (1)], at most 8; world space, towards the
//            light; azimuth about +y from +z towards +x, elevation above the xz
//            plane (two lights: elevation 45 azimuth 30 E 1, elevation 20
//            azimuth 210 E 0.4)
//   size     [width, height]                                     ([640, 480])
//   tiling   repeats of the sample over the mesh's uv, t or [u, v]   (1)
//   mode     "filter" | "reconstruct" | "raw"                     (filter)
// --size and --mode on the command line win over the file's.
//
// A slice is rendered at the finest level's size (one pixel per texel) unless
// --size says otherwise, or at level N's size with that level alone (--level N,
// 0 the coarsest as in `lobe eval`; a scene with --level reads that level only);
// smaller sizes read coarser mips. --mode raw renders the measured BTF the project
// was fitted on (its stored input reference, or --input INPUT).
//
// --synthesize WxH renders a surface of W x H sample texels through section 6.3's
// coordinate map S (synth/CoordinateSynthesis.h, seed --seed): a slice is then one
// pixel per surface texel unless --size says otherwise, a scene repeats the surface
// `tiling` times. --tile WxH renders the same surface with the sample tiled (the
// baseline synthesis is compared with).

#include "RenderCommand.h"
#include "CliArgs.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "lobe/btf/Sampling.h"
#include "lobe/export/Exporter.h"
#include "lobe/gpu/Camera.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/MaterialRenderer.h"
#include "lobe/gpu/Mesh.h"
#include "lobe/gpu/ParameterMips.h"
#include "lobe/gpu/SliceReference.h"
#include "lobe/io/ImageFile.h"
#include "lobe/io/Input.h"
#include "lobe/project/Project.h"
#include "lobe/synth/CoordinateSynthesis.h"
#include "lobe/util/Error.h"
#include "lobe/util/Log.h"

namespace lobe::cli {
namespace {

using nlohmann::json;
using namespace lobe::gpu;

// "WxH", each 1..16384.
std::pair<int, int> parseSize(const std::string& value, const std::string& option = "--size") {
  const auto x = value.find('x');
  char* end = nullptr;
  const std::string a = value.substr(0, x);
  const long w = std::strtol(a.c_str(), &end, 10);
  bool ok = x != std::string::npos && !a.empty() && !*end;
  const std::string b = ok ? value.substr(x + 1) : "";
  const long h = std::strtol(b.c_str(), &end, 10);
  ok = ok && !b.empty() && !*end && w >= 1 && h >= 1 && w <= 16384 && h <= 16384;
  if (!ok)
    throw InputError("render: " + option + " expects WxH (1..16384 each), got '" + value + "'");
  return {int(w), int(h)};
}

std::optional<RenderMode> modeNamed(const std::string& name) {
  for (RenderMode m :
       {RenderMode::FilterThenReconstruct, RenderMode::ReconstructThenFilter, RenderMode::RawData})
    if (name == toString(m)) return m;
  return std::nullopt;
}

RenderMode parseMode(const std::string& where, const std::string& name) {
  const auto m = modeNamed(name);
  if (!m) throw InputError(where + " must be filter, reconstruct or raw, got '" + name + "'");
  return *m;
}

// ---- scene files ---------------------------------------------------------------

struct Scene {
  std::string mesh = "sphere";
  std::optional<Camera> camera;  // none: framed from the mesh
  std::vector<DirectionalLight> lights;
  int width = 640, height = 480;
  Eigen::Vector2f tiling{1.0f, 1.0f};
  RenderMode mode = RenderMode::FilterThenReconstruct;
};

// Reads one JSON object of a scene file, refusing keys it does not know, so a
// misspelt key is an error rather than a silently ignored setting.
class SceneReader {
 public:
  explicit SceneReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw InputError(file_ + ": " + key + ": " + problem);
  }
  void onlyKeys(const json& object, const std::string& where,
                const std::vector<std::string>& known) const {
    if (!object.is_object()) fail(where.empty() ? "scene" : where, "expected an object");
    for (const auto& [key, value] : object.items())
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        std::string list;
        for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
        fail(where.empty() ? key : where + "." + key, "unknown key (known: " + list + ")");
      }
  }
  double number(const json& v, const std::string& key) const {
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(key, "expected a number");
    return v.get<double>();
  }
  Eigen::Vector3f vector3(const json& v, const std::string& key) const {
    if (!v.is_array() || v.size() != 3) fail(key, "expected [x, y, z]");
    return Eigen::Vector3f(float(number(v[0], key)), float(number(v[1], key)),
                           float(number(v[2], key)));
  }
  Eigen::Vector3f colour(const json& v, const std::string& key) const {
    if (v.is_number()) return Eigen::Vector3f::Constant(float(number(v, key)));
    if (!v.is_array() || v.size() != 3) fail(key, "expected a number or [r, g, b]");
    return vector3(v, key);
  }

  Scene read() const {
    std::ifstream in(file_);
    if (!in) throw InputError(file_ + ": cannot open scene file");
    json j;
    try {
      j = json::parse(in);
    } catch (const json::exception& e) {
      throw InputError(file_ + ": not valid JSON (" + std::string(e.what()) + ")");
    }
    onlyKeys(j, "", {"mesh", "camera", "lights", "size", "tiling", "mode"});
    Scene s;
    if (j.contains("mesh")) {
      const json& m = j["mesh"];
      if (!m.is_string() || (m != "sphere" && m != "plane" && m != "cloth"))
        fail("mesh", "must be \"sphere\", \"plane\" or \"cloth\", got " + m.dump());
      s.mesh = m.get<std::string>();
    }
    if (j.contains("camera")) {
      const json& c = j["camera"];
      onlyKeys(c, "camera", {"eye", "target", "up", "fov"});
      Camera cam = defaultCamera(s.mesh);
      if (c.contains("eye")) cam.eye = vector3(c["eye"], "camera.eye");
      if (c.contains("target")) cam.target = vector3(c["target"], "camera.target");
      if (c.contains("up")) cam.up = vector3(c["up"], "camera.up");
      if (c.contains("fov")) cam.fovYDeg = float(number(c["fov"], "camera.fov"));
      if (!(cam.fovYDeg > 0.0f && cam.fovYDeg < 180.0f))
        fail("camera.fov", "must lie in (0, 180) degrees");
      if ((cam.eye - cam.target).norm() <= 0.0f) fail("camera", "eye and target coincide");
      if (cam.up.norm() <= 0.0f) fail("camera.up", "must not be zero");
      s.camera = cam;
    }
    if (j.contains("lights")) {
      const json& ls = j["lights"];
      if (!ls.is_array()) fail("lights", "expected a list of lights");
      if (ls.size() > std::size_t(kMaxDirectionalLights))
        fail("lights", "at most " + std::to_string(kMaxDirectionalLights) + " lights");
      for (std::size_t i = 0; i < ls.size(); ++i) s.lights.push_back(light(ls[i], i));
    } else {
      s.lights = {angledLight(45, 30, Eigen::Vector3f::Constant(1.0f)),
                  angledLight(20, 210, Eigen::Vector3f::Constant(0.4f))};
    }
    if (j.contains("size")) {
      const json& z = j["size"];
      if (!z.is_array() || z.size() != 2 || !z[0].is_number_integer() ||
          !z[1].is_number_integer() || z[0].get<long>() < 1 || z[1].get<long>() < 1 ||
          z[0].get<long>() > 16384 || z[1].get<long>() > 16384)
        fail("size", "expected [width, height], integers in 1..16384");
      s.width = z[0].get<int>();
      s.height = z[1].get<int>();
    }
    if (j.contains("tiling")) {
      const json& t = j["tiling"];
      if (t.is_number()) {
        s.tiling.setConstant(float(number(t, "tiling")));
      } else if (t.is_array() && t.size() == 2) {
        s.tiling = {float(number(t[0], "tiling")), float(number(t[1], "tiling"))};
      } else {
        fail("tiling", "expected a number or [u, v]");
      }
      if (!(s.tiling.minCoeff() > 0.0f)) fail("tiling", "must be positive");
    }
    if (j.contains("mode")) {
      if (!j["mode"].is_string()) fail("mode", "expected \"filter\", \"reconstruct\" or \"raw\"");
      s.mode = parseMode(file_ + ": mode", j["mode"].get<std::string>());
    }
    return s;
  }

  static DirectionalLight angledLight(double elevationDeg, double azimuthDeg,
                                      const Eigen::Vector3f& E) {
    const double el = elevationDeg * std::numbers::pi / 180.0;
    const double az = azimuthDeg * std::numbers::pi / 180.0;
    return {Eigen::Vector3f(float(std::cos(el) * std::sin(az)), float(std::sin(el)),
                            float(std::cos(el) * std::cos(az))),
            E};
  }

  static Camera defaultCamera(const std::string& mesh) {
    // From the front (+z) and a little above; the plane is seen at 55 degrees.
    if (mesh == "plane") return Camera::orbit({0, 0, 0}, 3.2f, 0.0f, 55.0f);
    if (mesh == "cloth") return Camera::orbit({0, 0, 0}, 3.6f, 15.0f, 10.0f);
    return Camera::orbit({0, 0, 0}, 3.2f, 0.0f, 8.0f);
  }

 private:
  DirectionalLight light(const json& l, std::size_t i) const {
    const std::string where = "lights[" + std::to_string(i) + "]";
    onlyKeys(l, where, {"direction", "elevation", "azimuth", "intensity"});
    const Eigen::Vector3f E = l.contains("intensity") ? colour(l["intensity"], where + ".intensity")
                                                      : Eigen::Vector3f::Constant(1.0f);
    if (l.contains("direction")) {
      if (l.contains("elevation") || l.contains("azimuth"))
        fail(where, "give direction, or elevation and azimuth, not both");
      const Eigen::Vector3f d = vector3(l["direction"], where + ".direction");
      if (d.norm() <= 0.0f) fail(where + ".direction", "must not be zero");
      return {d.normalized(), E};
    }
    if (!l.contains("elevation") || !l.contains("azimuth"))
      fail(where, "give direction, or elevation and azimuth");
    return angledLight(number(l["elevation"], where + ".elevation"),
                       number(l["azimuth"], where + ".azimuth"), E);
  }

  std::string file_;
};

Mesh meshNamed(const std::string& name) {
  if (name == "plane") return Mesh::plane();
  if (name == "cloth") return Mesh::cloth();
  return Mesh::sphere();
}

// ---- rendering -------------------------------------------------------------------

std::unique_ptr<io::BtfSource> openRawInput(const std::string& input, const Project& project,
                                            const std::string& projectPath) {
  auto source = io::openInput(input);
  for (const std::string& w : source->warnings()) log::warning(w);
  if (source->width() != project.width || source->height() != project.height)
    throw InputError(input + ": " + std::to_string(source->width()) + "x" +
                     std::to_string(source->height()) + " texels, but " + projectPath +
                     " was fitted on " + std::to_string(project.width) + "x" +
                     std::to_string(project.height));
  return source;
}

void writeOutput(const std::string& path, int width, int height, const std::vector<float>& rgb) {
  io::writeImage(path, width, height, rgb.data());
  std::printf("%s\n", path.c_str());
}

}  // namespace

int cmdRender(int argc, char** argv) {
  // Every render option takes a value.
  const Args a(argc, argv, 2, *findCommand("render"), "render: ");
  const std::string projectPath = a.onlyPositional("PROJECT");
  const bool slice = a.has("--light") || a.has("--view");
  if (slice == a.has("--scene") || (slice && !(a.has("--light") && a.has("--view"))))
    throw InputError("render: give --light T,P --view T,P (a slice) or --scene SCENE.json");
  if (!a.has("-o")) throw InputError("render: -o IMAGE is required");
  const std::string output = a.get("-o");
  const std::string backend = a.get("--backend", "gl");
  if (backend != "gl" && backend != "cpu")
    throw InputError("render: --backend must be gl or cpu, got '" + backend + "'");
  // The PBR fallback an export writes (docs/EXPORT.md): a CPU slice of the finest level.
  if (a.has("--mode") && a.get("--mode") == "fallback") {
    if (!slice) throw InputError("render: --mode fallback renders texture-space slices only");
    const Direction l = parseDirection("--light", a.get("--light"), "render: ");
    const Direction v = parseDirection("--view", a.get("--view"), "render: ");
    exports::ExportOptions eo;
    eo.input = a.get("--input", "");
    const exports::PbrFallback f = exports::projectFallback(loadProject(projectPath), eo);
    writeOutput(output, f.width, f.height, exports::fallbackSlice(f, l.w, v.w));
    return 0;
  }
  std::optional<RenderMode> modeFlag;
  if (a.has("--mode")) modeFlag = parseMode("render: --mode", a.get("--mode"));
  std::optional<std::pair<int, int>> sizeFlag;
  if (a.has("--size")) sizeFlag = parseSize(a.get("--size"));
  // A surface larger than the sample (section 6.3): synthesized through S, or the
  // sample tiled over it (the baseline), W x H sample texels.
  if (a.has("--synthesize") && a.has("--tile"))
    throw InputError("render: give --synthesize WxH or --tile WxH, not both");
  const std::string surfaceFlag = a.has("--synthesize") ? "--synthesize" : "--tile";
  std::optional<std::pair<int, int>> surface;
  if (a.has(surfaceFlag)) surface = parseSize(a.get(surfaceFlag), surfaceFlag);
  std::uint64_t seed = 1;
  if (a.has("--seed")) {
    const std::string v = a.get("--seed");
    char* end = nullptr;
    const unsigned long long n = std::strtoull(v.c_str(), &end, 10);
    if (v.empty() || *end || v[0] == '-')
      throw InputError("render: --seed expects a non-negative integer, got '" + v + "'");
    if (!a.has("--synthesize")) throw InputError("render: --seed needs --synthesize WxH");
    seed = n;
  }
  if (surface && backend == "cpu")
    throw InputError("render: " + surfaceFlag + " renders on the GPU (--backend gl)");
  if (surface && a.has("--level"))
    throw InputError("render: " + surfaceFlag + " renders every level; leave out --level");

  // Everything the user gave is checked before any file is read.
  std::optional<Scene> scene;
  Direction light, view;
  if (slice) {
    light = parseDirection("--light", a.get("--light"), "render: ");
    view = parseDirection("--view", a.get("--view"), "render: ");
  } else {
    scene = SceneReader(a.get("--scene")).read();
    if (backend == "cpu")
      throw InputError("render: --backend cpu renders texture-space slices only");
  }
  const RenderMode mode = modeFlag ? *modeFlag
                          : scene  ? scene->mode
                                   : RenderMode::FilterThenReconstruct;
  if (backend == "cpu" && mode == RenderMode::RawData)
    throw InputError("render: --backend cpu renders the fitted parameters (filter, reconstruct)");
  if (surface && mode == RenderMode::RawData)
    throw InputError("render: " + surfaceFlag +
                     " reads the fitted parameters (filter, reconstruct), not --mode raw");

  const Project project = loadProject(projectPath);
  const ParameterMips mips = ParameterMips::fromProject(project);
  RenderOptions options;
  options.mode = mode;
  int width = mips.mip(0).width, height = mips.mip(0).height;
  if (a.has("--level")) {
    const std::string v = a.get("--level");
    char* end = nullptr;
    const long level = std::strtol(v.c_str(), &end, 10);
    const int levels = mips.pyramidLevels();
    if (v.empty() || *end || level < 0 || level >= levels)
      throw InputError("render: --level expects 0.." + std::to_string(levels - 1) + " (" +
                       projectPath + " has " + std::to_string(levels) +
                       " levels, 0 the coarsest), got '" + v + "'");
    const int mip = mips.mipOfLevel(int(level));
    if (mip < 0)
      throw InputError("render: level " + v + " of " + projectPath +
                       " is not a mip level: its size leaves GL's halving chain (levels " +
                       std::to_string(levels - mips.count()) + ".." + std::to_string(levels - 1) +
                       " are)");
    options.lod = float(mip);
    width = mips.mip(mip).width;
    height = mips.mip(mip).height;
  }
  std::optional<synth::CoordinateMap> map;
  if (surface) {
    const ParameterMip& finest = mips.mip(0);
    if (a.has("--synthesize")) {
      synth::SynthesisSettings settings;
      std::tie(settings.width, settings.height) = *surface;
      settings.seed = seed;
      map = synth::synthesizeCoordinates(
          synth::appearanceFeatures(mips.layout(), finest.width, finest.height,
                                    finest.params.data()),
          settings);
    } else {
      map = synth::tiledCoordinates(finest.width, finest.height, surface->first, surface->second);
    }
    std::tie(width, height) = *surface;  // one pixel per surface texel
  }
  if (scene) {
    width = scene->width;
    height = scene->height;
  }
  if (sizeFlag) std::tie(width, height) = *sizeFlag;
  // A slice takes the exact level of detail, log2 of texels per pixel, on both
  // backends: drivers may approximate it (llvmpipe's is 0.389 for 0.415), and a
  // slice is for comparing. The GPU still filters in hardware (textureLod).
  if (slice && !options.lod && map)
    options.lod = float(std::max(
        0.0, std::log2(std::max(double(map->width) / width, double(map->height) / height))));
  if (slice && !options.lod) options.lod = float(SliceReference(mips).levelOfDetail(width, height));

  if (slice && backend == "cpu") {
    const SliceReference reference(mips);
    writeOutput(output, width, height, reference.render(width, height, light.w, view.w, options));
    return 0;
  }

  std::unique_ptr<MaterialRenderer> renderer;
  try {
    renderer = MaterialRenderer::headless();
  } catch (const GpuUnavailable& e) {
    // Only a slice the user did not ask the GPU for has a CPU path to fall back on.
    if (!slice || a.has("--backend") || mode == RenderMode::RawData || map) throw;
    log::warning(std::string(e.what()) + "; rendering the slice on the CPU");
    const SliceReference reference(mips);
    writeOutput(output, width, height, reference.render(width, height, light.w, view.w, options));
    return 0;
  }
  std::unique_ptr<io::BtfSource> source;
  if (mode == RenderMode::RawData) {
    source = openRawInput(a.get("--input", project.input), project, projectPath);
    renderer->setMeasured(*source);
  } else {
    renderer->setParameters(&mips);
    if (map) renderer->setSynthesis(&*map);
  }
  std::vector<float> rgb;
  if (slice) {
    rgb =
        renderer->renderSlice(width, height, light.w.cast<float>(), view.w.cast<float>(), options);
  } else {
    renderer->setMesh(meshNamed(scene->mesh));
    const Camera camera = scene->camera ? *scene->camera : SceneReader::defaultCamera(scene->mesh);
    rgb = renderer->renderScene(width, height, camera, scene->lights, options, scene->tiling);
  }
  writeOutput(output, width, height, rgb);
  return 0;
}

}  // namespace lobe::cli
