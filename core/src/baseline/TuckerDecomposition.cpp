#include "TuckerDecomposition.h"

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <limits>

namespace lobe::baseline {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// Texel t as three channel slices D_c(l, v) = X(v, l, c, t), light-mode rows, view-mode columns.
using ChannelSlices = std::array<MatrixXd, lobe::Btf::kChannels>;

void loadTexel(const lobe::Btf& btf, const Shape& s, int t, ChannelSlices& D) {
  const float* x = btf.abrdf(t);
  for (int c = 0; c < lobe::Btf::kChannels; ++c) {
    D[std::size_t(c)].resize(s.L, s.V);
    for (int v = 0; v < s.V; ++v)
      for (int l = 0; l < s.L; ++l)
        D[std::size_t(c)](l, v) = x[(v * s.L + l) * lobe::Btf::kChannels + c];
  }
}

// The Gram matrices of the mode-n unfoldings X_(n) X_(n)^T for the view, light and colour modes
// (HOSVD, De Lathauwer et al. 2000); the texel mode's T x T Gram is never formed.
struct ModeGrams {
  MatrixXd view, light, colour;  // V x V and L x L (lower triangles), 3 x 3
  ModeGrams& operator+=(const ModeGrams& o) {
    view += o.view;
    light += o.light;
    colour += o.colour;
    return *this;
  }
};

ModeGrams modeGrams(const lobe::Btf& btf, const Shape& s) {
  constexpr int C = lobe::Btf::kChannels;
  const ModeGrams zero{MatrixXd::Zero(s.V, s.V), MatrixXd::Zero(s.L, s.L), MatrixXd::Zero(C, C)};
  return sumOverTexels(s.T, zero, [&](int t0, int t1, ModeGrams& g) {
    // Side by side, the slices of a block are the unfoldings' columns: one rank update each.
    const int n = t1 - t0;
    MatrixXd lightColumns(s.L, C * s.V * n), viewColumns(s.V, C * s.L * n);
    ChannelSlices D;
    for (int t = t0; t < t1; ++t) {
      loadTexel(btf, s, t, D);
      for (int c = 0; c < C; ++c) {
        const int slot = C * (t - t0) + c;
        lightColumns.middleCols(slot * s.V, s.V) = D[std::size_t(c)];
        viewColumns.middleCols(slot * s.L, s.L) = D[std::size_t(c)].transpose();
      }
      const MatrixXd rho =
          Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, C, Eigen::RowMajor>>(btf.abrdf(t),
                                                                                     s.V * s.L, C)
              .cast<double>();
      g.colour.noalias() += rho.transpose() * rho;
    }
    g.light.selfadjointView<Eigen::Lower>().rankUpdate(lightColumns);
    g.view.selfadjointView<Eigen::Lower>().rankUpdate(viewColumns);
  });
}

}  // namespace

Shape shapeOf(const lobe::Btf& btf) {
  return {btf.texelCount(), btf.sampling().viewCount(), btf.sampling().lightCount()};
}

Spectrum descendingSpectrum(const MatrixXd& gram) {
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eigen(gram);
  return {eigen.eigenvectors().rowwise().reverse(), eigen.eigenvalues().reverse()};
}

VectorXd descendingEigenvalues(const MatrixXd& gram) {
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eigen(gram, Eigen::EigenvaluesOnly);
  return eigen.eigenvalues().reverse();
}

double zeroEigenvalueTolerance(const VectorXd& descending) {
  if (descending.size() == 0) return 0.0;
  return std::max(
      0.0, double(descending.size()) * std::numeric_limits<double>::epsilon() * descending(0));
}

ModeSpectra modeSpectra(const lobe::Btf& btf, const Shape& s) {
  const ModeGrams g = modeGrams(btf, s);
  return {descendingSpectrum(g.view), descendingSpectrum(g.light), descendingSpectrum(g.colour),
          g.colour.trace()};
}

MatrixXd projectBlock(const lobe::Btf& btf, const Shape& s, const ModeFactors& F, int t0, int t1) {
  const int a = int(F.view.cols()), b = int(F.light.cols()), d = int(F.colour.cols());
  MatrixXd Y(a * b * d, t1 - t0);
  ChannelSlices D;
  std::array<MatrixXd, lobe::Btf::kChannels> A;
  for (int t = t0; t < t1; ++t) {
    loadTexel(btf, s, t, D);
    for (std::size_t c = 0; c < A.size(); ++c)
      A[c].noalias() = F.light.transpose() * D[c] * F.view;  // b x a
    double* y = Y.col(t - t0).data();
    for (int i = 0; i < a; ++i)
      for (int j = 0; j < b; ++j)
        for (int cc = 0; cc < d; ++cc)
          y[(i * b + j) * d + cc] = F.colour(0, cc) * A[0](j, i) + F.colour(1, cc) * A[1](j, i) +
                                    F.colour(2, cc) * A[2](j, i);
  }
  return Y;
}

MatrixXd projectedGram(const lobe::Btf& btf, const Shape& s, const ModeFactors& F) {
  const int P = F.coreSlice();
  return sumOverTexels(s.T, MatrixXd(MatrixXd::Zero(P, P)), [&](int t0, int t1, MatrixXd& G) {
    G.selfadjointView<Eigen::Lower>().rankUpdate(projectBlock(btf, s, F, t0, t1));
  });
}

TexelStep texelStep(const lobe::Btf& btf, const Shape& s, const ModeFactors& F, int Rt) {
  const int P = F.coreSlice();
  if (s.T < P) {
    // Fewer texels than core slice entries: the T x T Gram Y Y^T is the smaller eigenproblem
    // (its eigenvectors are U directly), and Y itself is smaller than a P x P Gram.
    MatrixXd Y(s.T, P);
    forEachBlock(s.T, [&](int t0, int t1) {
      Y.middleRows(t0, t1 - t0) = projectBlock(btf, s, F, t0, t1).transpose();
    });
    const Spectrum gram = descendingSpectrum(Y * Y.transpose());
    const double tolerance = zeroEigenvalueTolerance(gram.values);
    TexelStep step{MatrixXd::Zero(s.T, Rt), MatrixXd()};
    for (int r = 0; r < Rt; ++r)
      if (gram.values(r) > tolerance) step.texel.col(r) = gram.vectors.col(r);
    step.core = step.texel.transpose() * Y;  // U_r^T Y = S_r W_r^T
    return step;
  }
  const Spectrum gram = descendingSpectrum(projectedGram(btf, s, F));
  const double tolerance = zeroEigenvalueTolerance(gram.values);
  VectorXd invSigma = VectorXd::Zero(Rt);
  TexelStep step{MatrixXd(s.T, Rt), MatrixXd::Zero(Rt, P)};
  for (int r = 0; r < Rt; ++r) {
    if (!(gram.values(r) > tolerance)) continue;
    const double sigma = std::sqrt(gram.values(r));
    invSigma(r) = 1.0 / sigma;
    step.core.row(r) = sigma * gram.vectors.col(r).transpose();
  }
  const MatrixXd W = gram.vectors.leftCols(Rt) * invSigma.asDiagonal();  // P x Rt
  forEachBlock(s.T, [&](int t0, int t1) {
    step.texel.middleRows(t0, t1 - t0).noalias() = projectBlock(btf, s, F, t0, t1).transpose() * W;
  });
  return step;
}

MatrixXd hooiFactor(const lobe::Btf& btf, const Shape& s, const ModeFactors& F,
                    const MatrixXd& texel, Mode mode) {
  ModeFactors open = F;
  MatrixXd& unprojected = mode == Mode::View    ? open.view
                          : mode == Mode::Light ? open.light
                                                : open.colour;
  const int dim = int(unprojected.rows()), rank = int(unprojected.cols());
  unprojected = MatrixXd::Identity(dim, dim);
  const int P = open.coreSlice(), Rt = int(texel.cols());
  const MatrixXd Z =
      sumOverTexels(s.T, MatrixXd(MatrixXd::Zero(P, Rt)), [&](int t0, int t1, MatrixXd& acc) {
        acc.noalias() += projectBlock(btf, s, open, t0, t1) * texel.middleRows(t0, t1 - t0);
      });

  // Z's rows are p = (i b + j) d + cc; the mode-n unfolding puts that mode's index on the rows.
  const int b = int(open.light.cols()), d = int(open.colour.cols());
  const int others = P / dim;
  MatrixXd unfolding(dim, std::size_t(others) * Rt);
  for (int p = 0; p < P; ++p) {
    const int i = p / (b * d), j = (p / d) % b, cc = p % d;
    const int row = mode == Mode::View ? i : mode == Mode::Light ? j : cc;
    const int other = mode == Mode::View    ? j * d + cc
                      : mode == Mode::Light ? i * d + cc
                                            : i * b + j;
    for (int r = 0; r < Rt; ++r) unfolding(row, other + others * r) = Z(p, r);
  }
  const MatrixXd gram = unfolding * unfolding.transpose();
  return descendingSpectrum(gram).vectors.leftCols(rank);
}

MatrixXd basisOf(const Shape& s, const ModeFactors& F, const MatrixXd& core) {
  constexpr int C = lobe::Btf::kChannels;
  const int Rv = int(F.view.cols()), Rl = int(F.light.cols()), Rc = int(F.colour.cols());
  const int Rt = int(core.rows());
  MatrixXd B(s.K3(), Rt);
  tbb::parallel_for(0, Rt, [&](int r) {
    std::array<MatrixXd, C> slice;  // slice[c](v, l)
    for (MatrixXd& m : slice) m = MatrixXd::Zero(s.V, s.L);
    MatrixXd G(Rv, Rl);
    for (int cc = 0; cc < Rc; ++cc) {
      for (int i = 0; i < Rv; ++i)
        for (int j = 0; j < Rl; ++j) G(i, j) = core(r, (i * Rl + j) * Rc + cc);
      const MatrixXd M = F.view * G * F.light.transpose();  // V x L
      for (int c = 0; c < C; ++c) slice[std::size_t(c)] += F.colour(c, cc) * M;
    }
    for (int v = 0; v < s.V; ++v)
      for (int l = 0; l < s.L; ++l)
        for (int c = 0; c < C; ++c) B((v * s.L + l) * C + c, r) = slice[std::size_t(c)](v, l);
  });
  return B;
}

}  // namespace lobe::baseline
