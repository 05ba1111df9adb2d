#include "lobe/fit/GaussNewtonSystem.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "lobe/btf/Btf.h"
#include "lobe/model/LobeProduct.h"
#include "lobe/model/ModelConstants.h"
#include "lobe/model/SrbfReference.h"

namespace lobe {

// The Jacobian has structure that a plain J^T J ignores. For channel c the row of
// a lobe-local parameter q of lobe j (its centres and bandwidths) is
// mu_jc d_q, with d_q = sqrt(w) G_j dE_j/dq the same for every channel; a mu row
// is sqrt(w) G_j in its own channel only; an alpha row is a_c = sum_j mu_jc A_j.
// So the local-local block is (sum_k d d^T) scaled blockwise by
// M_jj' = sum_c mu_jc mu_j'c: one rank update of the lobe-local vector instead
// of three of the whole row, about 4x fewer operations for J = 8, Np = 3.
namespace {

// The layout index of lobe j's local parameter q in [0, 4 Np): (v, 0..2) the
// centre of variate v, (v, 3) its bandwidth.
int localIndex(const ParameterLayout& L, int j, int q) {
  const int v = q / 4, a = q % 4;
  return a < 3 ? L.xi(j, v) + a : L.lambda(j, v);
}

// withGradient false: H alone, from the subsampled pairs only (E and g are not
// formed, and the pairs outside the subsample are not visited).
double assemble(const Btf& btf, int texel, const ParameterLayout& L, const double* x,
                const std::vector<int>& free, Eigen::MatrixXd& Hfree, Eigen::VectorXd* gfree,
                int hessianStride) {
  using Eigen::MatrixXd;
  using Eigen::Vector3d;
  using Eigen::VectorXd;
  const int K = btf.pairCount(), J = L.J, Np = L.Np;
  const int perLobe = 4 * Np;  // xi (3) and lambda (1) per variate
  const int nLocal = J * perLobe, nAlpha = 2 * Np;
  const Sampling& S = btf.sampling();
  const float* rho = btf.abrdf(texel);

  const model::UnitCentres xi(L, x);
  Eigen::Matrix<double, Eigen::Dynamic, 3> mu(J, 3);
  for (int j = 0; j < J; ++j)
    for (int c = 0; c < 3; ++c) mu(j, c) = x[L.mu(j, c)];

  // The pairs of the Hessian's subsample are gathered in chunks of kChunk rows,
  // and every block of H is a product of chunk matrices: the lobe-local vectors
  // d (D), the lobe values sqrt(w) G_j (Gm) and, per channel c, the alpha rows
  // a_c (Ac[c]). The alpha-local block sum_c sum_j mu_jc a_c d_j^T is formed
  // from the per-channel products Ac[c]^T D at the end, since mu is constant.
  constexpr int kChunk = 128;
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMatrix D(kChunk, nLocal), Gm(kChunk, J);
  RowMatrix Ac[3] = {RowMatrix(kChunk, nAlpha), RowMatrix(kChunk, nAlpha),
                     RowMatrix(kChunk, nAlpha)};
  MatrixXd SDD = MatrixXd::Zero(nLocal, nLocal), GG = MatrixXd::Zero(J, J),
           GD = MatrixXd::Zero(J, nLocal);
  MatrixXd AA = MatrixXd::Zero(nAlpha, nAlpha);
  MatrixXd AcD[3], AcG[3];  // per channel: sum a_c d^T (nAlpha x nLocal), sum a_c G^T
  for (int c = 0; c < 3; ++c) {
    AcD[c] = MatrixXd::Zero(nAlpha, nLocal);
    AcG[c] = MatrixXd::Zero(nAlpha, J);
  }
  VectorXd gMu = VectorXd::Zero(3 * J), gLocal = VectorXd::Zero(nLocal),
           gAlpha = VectorXd::Zero(nAlpha);
  double E = 0.0;

  std::vector<Vector3d> psi(Np), u(Np);
  std::vector<double> invS(Np);
  std::vector<double> G(J);
  std::vector<char> capped(J);
  MatrixXd A(J, nAlpha);  // per sample: sqrt(w) G_j dE_j/dalpha
  Eigen::Matrix<double, Eigen::Dynamic, 3> aRows(nAlpha, 3);
  int m = 0;
  auto flush = [&] {
    if (m == 0) return;
    const auto Dm = D.topRows(m);
    const auto Gc = Gm.topRows(m);
    SDD.selfadjointView<Eigen::Lower>().rankUpdate(Dm.transpose());
    GG.noalias() += Gc.transpose() * Gc;
    GD.noalias() += Gc.transpose() * Dm;
    for (int c = 0; c < 3; ++c) {
      const auto a = Ac[c].topRows(m);
      AA.noalias() += a.transpose() * a;
      AcD[c].noalias() += a.transpose() * Dm;
      AcG[c].noalias() += a.transpose() * Gc;
    }
    m = 0;
  };
  const int stride = std::max(1, hessianStride);
  const bool withGradient = gfree != nullptr;
  for (int k = 0; k < K; k += withGradient ? 1 : stride) {
    // Pairs outside the Hessian's subsample add to E and g only.
    const bool inH = k % stride == 0;
    const Vector3d& l = S.light(k).w;
    const Vector3d& vv = S.view(k).w;
    const double sw = std::sqrt(double(S.weight(k)));
    for (int v = 0; v < Np; ++v) {
      u[v] = x[L.alpha(v, 0)] * l + x[L.alpha(v, 1)] * vv;
      psi[v] = model::psi(x[L.alpha(v, 0)], x[L.alpha(v, 1)], l, vv);
      // dpsi/du = (I - psi psi^T) / s, s = sqrt(|u|^2 + eps^2) (Eq. 12 guard).
      invS[v] = 1.0 / std::sqrt(u[v].squaredNorm() + model::kPsiEpsilon * model::kPsiEpsilon);
    }
    model::lobeProducts(L, x, xi, psi.data(), G.data(), capped.data());  // Eq. (4)
    Vector3d model = Vector3d::Zero();
    for (int j = 0; j < J; ++j) model += mu.row(j).transpose() * G[j];
    Vector3d r = Vector3d::Zero();
    if (withGradient) {
      for (int c = 0; c < 3; ++c) r[c] = sw * (model[c] - rho[3 * k + c]);
      E += r.squaredNorm();
    }

    // Lobe-local derivatives d (channel-free) and the alpha derivatives A_j.
    auto d = D.row(m);
    A.setZero();
    for (int j = 0; j < J; ++j) {
      Gm(m, j) = sw * G[j];
      const double a = capped[j] ? 0.0 : sw * G[j];
      for (int v = 0; v < Np; ++v) {
        const Vector3d& xiHat = xi.hat(j, v);
        const double dot = psi[v].dot(xiHat);
        const double lambda = x[L.lambda(j, v)];
        const Vector3d dXi = (psi[v] - xiHat * dot) * (xi.invNorm(j, v) * a * lambda);
        const int base = j * perLobe + 4 * v;
        d[base] = dXi[0];
        d[base + 1] = dXi[1];
        d[base + 2] = dXi[2];
        d[base + 3] = a * (dot - 1.0);
        if (a == 0.0) continue;
        const Vector3d q = a * lambda * xiHat;
        const Vector3d dU = (q - psi[v] * psi[v].dot(q)) * invS[v];
        A(j, 2 * v) = dU.dot(l);
        A(j, 2 * v + 1) = dU.dot(vv);
      }
    }
    // Per-channel alpha rows a_c and the lobe weights of the alpha-local block.
    aRows.noalias() = A.transpose() * mu;  // nAlpha x 3
    if (inH)
      for (int c = 0; c < 3; ++c) Ac[c].row(m) = aRows.col(c).transpose();
    // Gradient J^T r.
    for (int j = 0; withGradient && j < J; ++j) {
      for (int c = 0; c < 3; ++c) gMu[3 * j + c] += r[c] * Gm(m, j);
      gLocal.segment(j * perLobe, perLobe) +=
          mu.row(j).dot(r) * d.segment(j * perLobe, perLobe).transpose();
    }
    if (withGradient) gAlpha += aRows * r;
    if (inH && ++m == kChunk) flush();
  }
  flush();
  SDD.triangularView<Eigen::StrictlyUpper>() = SDD.transpose();
  // The alpha rows against the lobe-local ones: sum_c mu_jc (sum a_c d_j^T), and
  // against mu(j, c): sum a_c G_j.
  GaussNewtonBlocks B;
  B.SDD = std::move(SDD);
  B.GG = std::move(GG);
  B.GD = std::move(GD);
  B.AA = std::move(AA);
  B.AD.resize(nAlpha, nLocal);
  B.AG.resize(nAlpha, 3 * J);
  for (int j = 0; j < J; ++j) {
    const auto block = [&](int c) { return AcD[c].middleCols(j * perLobe, perLobe); };
    B.AD.middleCols(j * perLobe, perLobe) =
        mu(j, 0) * block(0) + mu(j, 1) * block(1) + mu(j, 2) * block(2);
    for (int c = 0; c < 3; ++c) B.AG.col(3 * j + c) = AcG[c].col(j);
  }
  Hfree.resize(int(free.size()), int(free.size()));
  gaussNewtonFromBlocks(L, x, B, stride, free, Hfree.data());
  if (gfree) {
    // g in the layout's order (the same places as H's rows), then the free entries.
    VectorXd g = VectorXd::Zero(L.size());
    for (int j = 0; j < J; ++j) {
      for (int c = 0; c < 3; ++c) g[L.mu(j, c)] = gMu[3 * j + c];
      for (int q = 0; q < perLobe; ++q) g[localIndex(L, j, q)] = gLocal[j * perLobe + q];
    }
    for (int i = 0; i < nAlpha; ++i) g[L.alphaOffset() + i] = gAlpha[i];
    gfree->resize(int(free.size()));
    for (std::size_t a = 0; a < free.size(); ++a) (*gfree)[Eigen::Index(a)] = g[free[a]];
  }
  return E;
}

}  // namespace

void GaussNewtonBlocks::resize(int J, int Np) {
  const int nLocal = 4 * Np * J, nAlpha = 2 * Np;
  SDD.setZero(nLocal, nLocal);
  GG.setZero(J, J);
  GD.setZero(J, nLocal);
  AA.setZero(nAlpha, nAlpha);
  AD.setZero(nAlpha, nLocal);
  AG.setZero(nAlpha, 3 * J);
}

void gaussNewtonFromBlocks(const ParameterLayout& L, const double* x, const GaussNewtonBlocks& B,
                           int stride, std::span<const int> free, double* Hfree) {
  using Eigen::MatrixXd;
  const int J = L.J, perLobe = 4 * L.Np, nAlpha = 2 * L.Np;
  Eigen::Matrix<double, Eigen::Dynamic, 3> mu(J, 3);
  for (int j = 0; j < J; ++j)
    for (int c = 0; c < 3; ++c) mu(j, c) = x[L.mu(j, c)];
  // Assemble in the layout's order, then keep the free rows and columns. The
  // subsample stands for all K pairs: every block times the stride. Every entry
  // of H is written below.
  const double s = double(std::max(1, stride));
  const int n = L.size();
  // With every parameter free (the optimized parameterization) H is the output.
  bool all = free.size() == std::size_t(n);
  for (std::size_t a = 0; all && a < free.size(); ++a) all = free[a] == int(a);
  thread_local MatrixXd layoutH;
  if (!all) layoutH.resize(n, n);
  Eigen::Map<MatrixXd> H(all ? Hfree : layoutH.data(), n, n);
  const MatrixXd M = s * (mu * mu.transpose());
  std::vector<int> local(std::size_t(J * perLobe));  // localIndex, in the blocks' order
  for (int j = 0; j < J; ++j)
    for (int q = 0; q < perLobe; ++q) local[j * perLobe + q] = localIndex(L, j, q);
  for (int j = 0; j < J; ++j) {
    for (int jj = 0; jj < J; ++jj) {
      for (int c = 0; c < 3; ++c)  // a mu row is sqrt(w) G_j in its own channel only
        for (int cc = 0; cc < 3; ++cc)
          H(L.mu(j, c), L.mu(jj, cc)) = c == cc ? s * B.GG(j, jj) : 0.0;
      for (int q = 0; q < perLobe; ++q)
        for (int p = 0; p < perLobe; ++p)
          H(local[j * perLobe + p], local[jj * perLobe + q]) =
              M(j, jj) * B.SDD(j * perLobe + p, jj * perLobe + q);
      for (int c = 0; c < 3; ++c)
        for (int q = 0; q < perLobe; ++q) {
          const double h = s * B.GD(j, jj * perLobe + q) * mu(jj, c);
          H(L.mu(j, c), local[jj * perLobe + q]) = h;
          H(local[jj * perLobe + q], L.mu(j, c)) = h;
        }
    }
  }
  for (int i = 0; i < nAlpha; ++i) {
    const int ai = L.alphaOffset() + i;
    for (int ii = 0; ii < nAlpha; ++ii) H(ai, L.alphaOffset() + ii) = s * B.AA(i, ii);
    for (int j = 0; j < J; ++j) {
      for (int q = 0; q < perLobe; ++q) {
        const double h = s * B.AD(i, j * perLobe + q);
        H(ai, local[j * perLobe + q]) = h;
        H(local[j * perLobe + q], ai) = h;
      }
      for (int c = 0; c < 3; ++c) {
        const double h = s * B.AG(i, 3 * j + c);
        H(ai, L.mu(j, c)) = h;
        H(L.mu(j, c), ai) = h;
      }
    }
  }
  if (all) return;
  const std::size_t nf = free.size();
  for (std::size_t a = 0; a < nf; ++a)
    for (std::size_t b = 0; b < nf; ++b) Hfree[a + b * nf] = H(free[a], free[b]);
}

double gaussNewtonSystem(const Btf& btf, int texel, const ParameterLayout& L, const double* x,
                         const std::vector<int>& free, Eigen::MatrixXd& H, Eigen::VectorXd& g,
                         int hessianStride) {
  return assemble(btf, texel, L, x, free, H, &g, hessianStride);
}

void gaussNewtonMatrix(const Btf& btf, int texel, const ParameterLayout& L, const double* x,
                       const std::vector<int>& free, Eigen::MatrixXd& H, int hessianStride) {
  assemble(btf, texel, L, x, free, H, nullptr, hessianStride);
}

}  // namespace lobe
