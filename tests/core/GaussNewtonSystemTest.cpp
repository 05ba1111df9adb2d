// The structured Gauss-Newton assembly against a plain J^T J over explicit
// Jacobian rows, and the Jacobian itself against the analytic gradient of Eq. (10).

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <span>

#include "ModelTestUtil.h"
#include "lobe/btf/Btf.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/GaussNewtonSystem.h"
#include "lobe/model/ModelConstants.h"
#include "lobe/model/SrbfReference.h"

namespace lobe {
namespace {

using Eigen::Vector3d;

// Every Jacobian row written out (3 rows per pair), folded by a rank update.
double naiveGaussNewton(const Btf& btf, int texel, const ParameterLayout& L, const double* x,
                        const std::vector<int>& free, Eigen::MatrixXd& H, Eigen::VectorXd& g) {
  using Eigen::Vector3d;
  const int K = btf.pairCount(), J = L.J, Np = L.Np, n = int(free.size());
  const Sampling& S = btf.sampling();
  const float* rho = btf.abrdf(texel);
  // Column of each layout entry in the free set, or -1.
  std::vector<int> column(L.size(), -1);
  for (int i = 0; i < n; ++i) column[free[i]] = i;

  std::vector<Vector3d> xiHat(J * Np);
  std::vector<double> invNorm(J * Np);
  for (int j = 0; j < J; ++j)
    for (int v = 0; v < Np; ++v) {
      const Vector3d xi(x[L.xi(j, v)], x[L.xi(j, v) + 1], x[L.xi(j, v) + 2]);
      const double norm = std::max(xi.norm(), model::kCentreNormMin);
      xiHat[j * Np + v] = xi / norm;
      invNorm[j * Np + v] = 1.0 / norm;
    }

  // Rows are assembled in chunks and folded into H with a rank update (GEMM speed).
  constexpr int kRows = 3 * 128;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> B(kRows, n);
  Eigen::VectorXd r(kRows);
  H.setZero(n, n);
  g.setZero(n);
  double E = 0.0;
  std::vector<Vector3d> psi(Np), u(Np);
  std::vector<double> G(J), dEdPsiScale(J);
  std::vector<char> live(J);
  int row = 0;
  auto flush = [&] {
    if (row == 0) return;
    H.selfadjointView<Eigen::Lower>().rankUpdate(B.topRows(row).transpose());
    g.noalias() += B.topRows(row).transpose() * r.head(row);
    row = 0;
  };
  for (int k = 0; k < K; ++k) {
    const Vector3d& l = S.light(k).w;
    const Vector3d& vv = S.view(k).w;
    const double sw = std::sqrt(double(S.weight(k)));
    for (int v = 0; v < Np; ++v) {
      u[v] = x[L.alpha(v, 0)] * l + x[L.alpha(v, 1)] * vv;
      psi[v] = model::psi(x[L.alpha(v, 0)], x[L.alpha(v, 1)], l, vv);
    }
    Vector3d model = Vector3d::Zero();
    for (int j = 0; j < J; ++j) {
      double e = 0.0;
      for (int v = 0; v < Np; ++v) e += x[L.lambda(j, v)] * (psi[v].dot(xiHat[j * Np + v]) - 1.0);
      live[j] = e <= model::kExponentMax;
      G[j] = std::exp(std::min(e, model::kExponentMax));
      for (int c = 0; c < 3; ++c) model[c] += x[L.mu(j, c)] * G[j];
    }
    for (int c = 0; c < 3; ++c) {
      auto b = B.row(row);
      b.setZero();
      const double res = sw * (model[c] - rho[3 * k + c]);
      r[row] = res;
      E += res * res;
      Eigen::Vector3d dPsiTotal[8];  // dE/dpsi_v for this channel, Np <= 8 (FitSettings)
      for (int v = 0; v < Np; ++v) dPsiTotal[v].setZero();
      for (int j = 0; j < J; ++j) {
        if (const int col = column[L.mu(j, c)]; col >= 0) b[col] = sw * G[j];
        if (!live[j]) continue;
        const double a = sw * x[L.mu(j, c)] * G[j];  // d residual / d exponent_j
        for (int v = 0; v < Np; ++v) {
          const int jn = j * Np + v;
          const double d = psi[v].dot(xiHat[jn]);
          const double lambda = x[L.lambda(j, v)];
          if (const int col = column[L.lambda(j, v)]; col >= 0) b[col] = a * (d - 1.0);
          const Vector3d dXi = (psi[v] - xiHat[jn] * d) * invNorm[jn] * (a * lambda);
          for (int q = 0; q < 3; ++q)
            if (const int col = column[L.xi(j, v) + q]; col >= 0) b[col] = dXi[q];
          dPsiTotal[v] += (a * lambda) * xiHat[jn];
        }
      }
      for (int v = 0; v < Np; ++v) {
        const int c0 = column[L.alpha(v, 0)], c1 = column[L.alpha(v, 1)];
        if (c0 < 0 && c1 < 0) continue;
        // dpsi/du = (I - psi psi^T) / s with s = sqrt(|u|^2 + eps^2) (Eq. 12 guard).
        const double s = std::sqrt(u[v].squaredNorm() + model::kPsiEpsilon * model::kPsiEpsilon);
        const Vector3d dU = (dPsiTotal[v] - psi[v] * psi[v].dot(dPsiTotal[v])) / s;
        if (c0 >= 0) b[c0] = dU.dot(l);
        if (c1 >= 0) b[c1] = dU.dot(vv);
      }
      if (++row == kRows) flush();
    }
  }
  flush();
  H.triangularView<Eigen::StrictlyUpper>() = H.transpose();
  return E;
}

void expectSystemsMatch(const ParameterLayout& L, const std::vector<double>& x, const Btf& btf,
                        const std::vector<int>& free) {
  Eigen::MatrixXd H, Hn;
  Eigen::VectorXd g, gn;
  const double E = gaussNewtonSystem(btf, 0, L, x.data(), free, H, g);
  const double En = naiveGaussNewton(btf, 0, L, x.data(), free, Hn, gn);
  EXPECT_NEAR(E, En, 1e-12 * En);
  const double hScale = Hn.cwiseAbs().maxCoeff(), gScale = gn.cwiseAbs().maxCoeff();
  EXPECT_LE((H - Hn).cwiseAbs().maxCoeff(), 1e-10 * hScale);
  EXPECT_LE((g - gn).cwiseAbs().maxCoeff(), 1e-10 * gScale);
  // J^T r is half the gradient of E (Eq. 10): an independent check of the rows.
  std::vector<double> grad(L.size());
  model::objective(L, x.data(), btf.sampling(), btf.abrdf(0), grad.data());
  for (std::size_t i = 0; i < free.size(); ++i)
    EXPECT_NEAR(2.0 * g[i], grad[free[i]], 1e-9 * 2 * gScale);
}

TEST(GaussNewtonSystem, StructuredAssemblyMatchesExplicitRows) {
  for (int seed = 1; seed <= 3; ++seed) {
    const ParameterLayout L{4, 3};
    const Btf btf = testing::randomBtf(1, testing::randomSampling(9, 8, 85.0, seed), seed);
    auto x = testing::randomParameters(L, 10 + seed, 0.5, 6.0);
    x[L.alpha(0, 0)] = 1.0;  // a degenerate Eq. (12) pair at l = v
    x[L.alpha(0, 1)] = -1.0;
    std::vector<int> all(L.size()), fixed(L.alphaOffset());
    for (int i = 0; i < L.size(); ++i) all[i] = i;
    for (int i = 0; i < L.alphaOffset(); ++i) fixed[i] = i;
    expectSystemsMatch(L, x, btf, all);
    expectSystemsMatch(L, x, btf, fixed);
  }
}

TEST(GaussNewtonSystem, CappedLobesAndSixVariates) {
  const ParameterLayout L{3, 6};
  const Btf btf = testing::randomBtf(1, testing::randomSampling(6, 6, 80.0, 5), 5);
  auto x = testing::randomParameters(L, 55, 0.5, 3.0);
  for (int n = 0; n < L.Np; ++n) x[L.lambda(2, n)] = -32.0;  // drives lobe 2 over the exponent cap
  std::vector<int> all(L.size());
  for (int i = 0; i < L.size(); ++i) all[i] = i;
  expectSystemsMatch(L, x, btf, all);
}

// hessianStride s: H is s times the sum over every s-th pair (the explicit rows
// with those pairs' weights times s and the others' zero), E and g stay exact.
TEST(GaussNewtonSystem, SubsampledHessianIsTheSubsampleTimesTheStride) {
  const ParameterLayout L{4, 3};
  const Sampling S = testing::randomSampling(9, 8, 85.0, 4);
  const Btf btf = testing::randomBtf(1, S, 4);
  const auto x = testing::randomParameters(L, 14, 0.5, 6.0);
  std::vector<int> all(L.size());
  for (int i = 0; i < L.size(); ++i) all[i] = i;
  for (const int s : {2, 5, 7}) {
    Sampling sub = S;
    std::vector<float> w(std::size_t(S.pairCount()));
    for (int k = 0; k < S.pairCount(); ++k)
      w[std::size_t(k)] = k % s == 0 ? float(s) * S.weight(k) : 0.0f;
    sub.setWeights(w);
    Btf subBtf(1, 1, sub);
    subBtf.data() = btf.data();
    Eigen::MatrixXd H, Hfull, Hn;
    Eigen::VectorXd g, gfull, gn;
    const double E = gaussNewtonSystem(btf, 0, L, x.data(), all, H, g, s);
    const double Efull = gaussNewtonSystem(btf, 0, L, x.data(), all, Hfull, gfull);
    naiveGaussNewton(subBtf, 0, L, x.data(), all, Hn, gn);
    EXPECT_EQ(E, Efull) << "stride " << s;
    EXPECT_LE((g - gfull).cwiseAbs().maxCoeff(), 1e-12 * gfull.cwiseAbs().maxCoeff());
    EXPECT_LE((H - Hn).cwiseAbs().maxCoeff(), 1e-10 * Hn.cwiseAbs().maxCoeff()) << "stride " << s;
    EXPECT_GT((H - Hfull).cwiseAbs().maxCoeff(), 1e-6 * Hfull.cwiseAbs().maxCoeff())
        << "a subsample differs from the full sum";
  }
}

// gaussNewtonMatrix visits only the subsampled pairs and forms H alone: the same
// matrix, bit for bit, as gaussNewtonSystem's at the same stride.
TEST(GaussNewtonSystem, MatrixAloneIsTheSystemsMatrix) {
  const ParameterLayout L{3, 3};
  const Sampling S = testing::randomSampling(9, 8, 85.0, 6);
  const Btf btf = testing::randomBtf(2, S, 6);
  const auto x = testing::randomParameters(L, 21, 0.5, 6.0);
  std::vector<int> free;
  for (int i = 0; i < L.alphaOffset(); ++i) free.push_back(i);  // fixed alphas
  for (const int s : {1, 3, 8}) {
    Eigen::MatrixXd H, Hsystem;
    Eigen::VectorXd g;
    gaussNewtonSystem(btf, 1, L, x.data(), free, Hsystem, g, s);
    gaussNewtonMatrix(btf, 1, L, x.data(), free, H, s);
    ASSERT_EQ(H.rows(), int(free.size()));
    EXPECT_TRUE(H == Hsystem) << "stride " << s << ": max difference "
                              << (H - Hsystem).cwiseAbs().maxCoeff();
  }
}

// The backend's Gauss-Newton matrix (CpuGaussNewtonKernel.h, SIMD lanes, the sums
// of each chunk in double) against the double assembly above, element by element
// relative to the Cauchy-Schwarz bound sqrt(H_aa H_bb) of each entry: within 5e-6 in
// double lanes (measured up to 1.1e-6: the bound directions and sqrt(w) are float)
// and within 2e-5 in float lanes (measured up to 1.5e-6: float rows and sums,
// fastExp, rsqrt with one Newton step). Layouts with remainders in every tile loop (J = 5, Np = 2;
// J = 3, Np = 6 with a capped lobe), both free sets and several strides.
void expectBackendMatrixMatches(const ParameterLayout& L, const std::vector<double>& x,
                                const Btf& btf, int texel, const std::vector<int>& free,
                                int stride) {
  for (const Precision precision : {Precision::Double, Precision::Float}) {
    CpuGradientBackend backend(precision);
    backend.bind(btf);
    Eigen::MatrixXd H(free.size(), free.size()), Href;
    const GaussNewtonItem item{texel, x.data(), H.data()};
    ASSERT_TRUE(backend.gaussNewtonMatrices(L, std::span(&item, 1), free, stride));
    gaussNewtonMatrix(btf, texel, L, x.data(), free, Href, stride);
    double worst = 0.0;
    for (int a = 0; a < H.rows(); ++a)
      for (int b = 0; b < H.cols(); ++b) {
        const double bound = std::sqrt(Href(a, a) * Href(b, b));
        if (bound > 0.0)
          worst = std::max(worst, std::abs(H(a, b) - Href(a, b)) / bound);
        else
          EXPECT_EQ(H(a, b), 0.0);
      }
    const double tolerance = precision == Precision::Double ? 5e-6 : 2e-5;
    EXPECT_LE(worst, tolerance) << (precision == Precision::Double ? "double" : "float")
                                << " lanes, J = " << L.J << ", Np = " << L.Np << ", stride "
                                << stride;
    if (std::getenv("LOBE_TEST_VERBOSE"))
      std::printf("J %d Np %d stride %d %s: largest relative difference %.3g\n", L.J, L.Np, stride,
                  precision == Precision::Double ? "double" : "float", worst);
  }
}

TEST(GaussNewtonSystem, BackendMatrixMatchesTheDoubleAssembly) {
  for (int seed = 1; seed <= 2; ++seed) {
    for (const ParameterLayout L : {ParameterLayout{8, 3}, ParameterLayout{5, 2}}) {
      const Btf btf = testing::randomBtf(2, testing::randomSampling(24, 23, 85.0, seed), seed);
      auto x = testing::randomParameters(L, 30 + seed, 0.5, 6.0);
      std::vector<int> all(L.size()), fixed(L.alphaOffset());
      for (int i = 0; i < L.size(); ++i) all[i] = i;
      for (int i = 0; i < L.alphaOffset(); ++i) fixed[i] = i;
      for (const int stride : {1, 3, 8}) {
        expectBackendMatrixMatches(L, x, btf, 1, all, stride);
        expectBackendMatrixMatches(L, x, btf, 0, fixed, stride);
      }
    }
  }
  const ParameterLayout L{3, 6};
  const Btf btf = testing::randomBtf(1, testing::randomSampling(6, 6, 80.0, 5), 5);
  auto x = testing::randomParameters(L, 55, 0.5, 3.0);
  for (int n = 0; n < L.Np; ++n) x[L.lambda(2, n)] = -32.0;  // lobe 2 over the exponent cap
  std::vector<int> all(L.size());
  for (int i = 0; i < L.size(); ++i) all[i] = i;
  expectBackendMatrixMatches(L, x, btf, 0, all, 1);
  expectBackendMatrixMatches(L, x, btf, 0, all, 2);
}

}  // namespace
}  // namespace lobe
