// The GPU foundation: a headless GL 4.3 context on llvmpipe (in CI) or a real GPU,
// the one #include resolver with #line, and the shared GLSL model evaluation
// against the double reference. These tests never skip: no context is a failure.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "GlObjects.h"
#include "GlProgram.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/ShaderLibrary.h"
#include "lobe/model/SrbfReference.h"

namespace lobe::gpu {
namespace {

GlContext& context() {
  static std::unique_ptr<GlContext> ctx = GlContext::createHeadless(true);
  return *ctx;
}

TEST(GlContext, CreatesAHeadless43CoreContext) {
  GlContext& ctx = context();
  EXPECT_FALSE(ctx.renderer().empty());
  GLint major = 0, minor = 0, profile = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  EXPECT_GE(major * 10 + minor, 43) << ctx.version();
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT);
  EXPECT_GE(ctx.maxComputeSharedBytes(), 32768);  // the GL 4.3 minimum
  EXPECT_NO_THROW(ctx.checkCurrent());
}

TEST(ShaderLibrary, ResolvesIncludesOnceWithLineDirectives) {
  const ShaderLibrary lib({{"a/main.comp", "void main() {}\n#include \"../b/x.glsl\"\nint z;\n"},
                           {"b/x.glsl", "#include \"y.glsl\"\nint x;\n#include \"y.glsl\"\n"},
                           {"b/y.glsl", "int y;\n"}});
  const ResolvedShader r = lib.resolve("a/main.comp", {{"N", "3"}});
  EXPECT_EQ(r.text,
            "#version 430 core\n#define N 3\n"
            "#line 100001 1\nvoid main() {}\n"
            "#line 200001 2\n"
            "#line 300001 3\nint y;\n"
            "#line 200002 2\nint x;\n#line 200004 2\n"
            "#line 100003 1\nint z;\n");
  ASSERT_EQ(r.files.size(), 4u);
  EXPECT_EQ(r.files[2], "shaders/b/x.glsl");
  EXPECT_EQ(r.annotateLog("2:200002(5): error: x\n0:300001(1): warning\n3(300001) : error"),
            "shaders/b/x.glsl:2(5): error: x\nshaders/b/y.glsl:1(1): warning\n"
            "shaders/b/y.glsl:1 : error");
}

TEST(ShaderLibrary, MissingIncludesAndCyclesNameTheFileAndLine) {
  const ShaderLibrary lib({{"m.comp", "\n#include \"nope.glsl\"\n"},
                           {"c1.glsl", "#include \"c2.glsl\"\n"},
                           {"c2.glsl", "#include \"c1.glsl\"\n"},
                           {"bad.glsl", "#include <x.glsl>\n"}});
  try {
    lib.resolve("m.comp");
    FAIL();
  } catch (const GpuError& e) {
    EXPECT_STREQ(e.what(), "shaders/m.comp:2: #include \"nope.glsl\": no such file in shaders/");
  }
  EXPECT_THROW(lib.resolve("c1.glsl"), GpuError);
  EXPECT_THROW(lib.resolve("bad.glsl"), GpuError);
}

TEST(GlProgram, DriverErrorsNameTheIncludedFileAndLine) {
  context();
  const ShaderLibrary lib(
      {{"e.comp",
        "layout(local_size_x = 1) in;\n#include \"common/broken.glsl\"\nvoid main() {}\n"},
       {"common/broken.glsl",
        "float ok() { return 1.0; }\nfloat bad() { return undefinedName; }\n"}});
  try {
    GlProgram::compute("e.comp", {}, lib);
    FAIL() << "compiled a broken shader";
  } catch (const GpuError& e) {
    EXPECT_NE(std::string(e.what()).find("shaders/common/broken.glsl:2"), std::string::npos)
        << e.what();
  }
}

// The GLSL rho^ of common/srbf.glsl against model::evaluate (double), at random
// parameters and directions, including negative bandwidths near the exponent cap.
TEST(SrbfGlsl, EvaluationMatchesTheDoubleReference) {
  context();
  const ParameterLayout L{5, 3};
  GlProgram program = GlProgram::compute("test/evaluate.comp", layoutDefines(L.J, L.Np));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto hemisphere = [&] {
    Eigen::Vector3d w;
    do w = Eigen::Vector3d(u(rng), u(rng), std::abs(u(rng)));
    while (w.norm() < 0.1);
    return Eigen::Vector3d(w.normalized());
  };
  for (int trial = 0; trial < 4; ++trial) {
    std::vector<double> x(L.size());
    for (int j = 0; j < L.J; ++j) {
      for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = 2.0 * u(rng);
      for (int n = 0; n < L.Np; ++n) {
        const Eigen::Vector3d xi = hemisphere() * (0.5 + std::abs(u(rng)));
        for (int a = 0; a < 3; ++a) x[L.xi(j, n) + a] = xi[a];
        x[L.lambda(j, n)] = trial == 3 ? 8.0 * u(rng) : 32.0 * std::abs(u(rng));
      }
    }
    for (int i = 0; i < 2 * L.Np; ++i) x[L.alphaOffset() + i] = u(rng);

    std::vector<float> packed;
    for (int j = 0; j < L.J; ++j)
      packed.insert(packed.end(),
                    {float(x[L.mu(j, 0)]), float(x[L.mu(j, 1)]), float(x[L.mu(j, 2)]), 0.0f});
    for (int j = 0; j < L.J; ++j)
      for (int n = 0; n < L.Np; ++n) {
        const Eigen::Vector3d xi(x[L.xi(j, n)], x[L.xi(j, n) + 1], x[L.xi(j, n) + 2]);
        const Eigen::Vector3d h = xi.normalized();
        packed.insert(packed.end(),
                      {float(h.x()), float(h.y()), float(h.z()), float(x[L.lambda(j, n)])});
      }
    for (int n = 0; n < L.Np; ++n)
      packed.insert(packed.end(), {float(x[L.alpha(n, 0)]), float(x[L.alpha(n, 1)]), 0.0f, 0.0f});

    const int K = 300;
    std::vector<float> lv;
    std::vector<Eigen::Vector3d> ls, vs;
    for (int k = 0; k < K; ++k) {
      ls.push_back(hemisphere());
      vs.push_back(hemisphere());
      for (const auto* w : {&ls.back(), &vs.back()})
        lv.insert(lv.end(), {float(w->x()), float(w->y()), float(w->z()), 0.0f});
    }
    GlBuffer params = createBuffer(GLsizeiptr(packed.size() * 4), packed.data());
    GlBuffer dirs = createBuffer(GLsizeiptr(lv.size() * 4), lv.data());
    GlBuffer result = createBuffer(GLsizeiptr(K * 16), nullptr);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, params.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, dirs.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, result.get());
    program.use();
    glUniform1i(program.uniform("pairCount"), K);
    glDispatchCompute((K + 63) / 64, 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    std::vector<float> out(4 * K);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, result.get());
    glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, GLsizeiptr(out.size() * 4), out.data());
    checkGlError("evaluate.comp");

    double maxAbs = 0.0, scale = 0.0;
    for (int k = 0; k < K; ++k) {
      const Eigen::Vector3d ref = model::evaluate(L, x.data(), ls[k], vs[k]);
      scale = std::max(scale, ref.cwiseAbs().maxCoeff());
      for (int c = 0; c < 3; ++c) maxAbs = std::max(maxAbs, std::abs(out[4 * k + c] - ref[c]));
    }
    // Float: exp(e) with |e| up to 3 * 32 * 2 carries a relative error of about
    // |e| * 2^-24 = 6e-6 per lobe; J = 5 lobes with |mu| <= 2 bound the sum by 10 G.
    EXPECT_LT(maxAbs, 2e-5 * std::max(1.0, scale)) << "trial " << trial;
  }
}

}  // namespace
}  // namespace lobe::gpu
