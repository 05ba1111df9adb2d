#include "lobe/baseline/TensorBaseline.h"

#include <tbb/parallel_for.h>

#include <Imath/half.h>
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lobe/metrics/Metrics.h"
#include "lobe/util/Error.h"

namespace lobe::baseline {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using FloatRows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Texels per GEMM block. Every pass streams the BTF in blocks, so no T x K double copy is ever
// held (UBO2003 at 256^2: 65536 x 19683 doubles would be 10 GB); a block of 32 texels is 5 MB.
constexpr int kBlock = 32;
// Partial sums are kept per chunk of texels, not per block: a fixed chunk count (from T alone)
// keeps the sums bit-identical on any thread count, and bounds the accumulators in memory.
constexpr int kMaxChunks = 16;
// Candidates whose pre-rounding errors differ by less than this fraction of ||X||^2 are a tie,
// broken by fewer bytes: 2^-22 is the squared unit roundoff of half (2^-11), the relative error
// that storing each number as half adds anyway, so a smaller gain is not worth bytes.
constexpr double kTieRelative = 0x1p-22;

// The tensor's dimensions: X(view v, light l, colour c, texel t) = btf.at(t, v L + l, c).
struct Shape {
  int T = 0, V = 0, L = 0;
  int K3() const { return V * L * lobe::Btf::kChannels; }
};

Shape shapeOf(const lobe::Btf& btf) {
  return {btf.texelCount(), btf.sampling().viewCount(), btf.sampling().lightCount()};
}

// Sums body(t0, t1, acc) over blocks of texels, in parallel over fixed chunks, then adds the
// chunk sums in chunk order.
template <typename Acc, typename Body>
Acc sumOverTexels(int T, const Acc& zero, const Body& body) {
  const int chunks = std::clamp(T / (4 * kBlock), 1, kMaxChunks);
  std::vector<Acc> partial(std::size_t(chunks), zero);
  tbb::parallel_for(0, chunks, [&](int i) {
    const int t0 = int(std::int64_t(T) * i / chunks);
    const int t1 = int(std::int64_t(T) * (i + 1) / chunks);
    for (int b0 = t0; b0 < t1; b0 += kBlock)
      body(b0, std::min(t1, b0 + kBlock), partial[std::size_t(i)]);
  });
  Acc total = std::move(partial[0]);
  for (std::size_t i = 1; i < partial.size(); ++i) total += partial[i];
  return total;
}

// Runs body(t0, t1) on every block of texels, in parallel (for per-texel outputs).
template <typename Body>
void forEachBlock(int T, const Body& body) {
  tbb::parallel_for(0, (T + kBlock - 1) / kBlock, [&](int block) {
    const int t0 = block * kBlock;
    body(t0, std::min(T, t0 + kBlock));
  });
}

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

// Eigenpairs of a symmetric matrix (its lower triangle is read), largest first.
struct Spectrum {
  MatrixXd vectors;
  VectorXd values;
};

Spectrum descendingSpectrum(const MatrixXd& gram) {
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eigen(gram);
  return {eigen.eigenvectors().rowwise().reverse(), eigen.eigenvalues().reverse()};
}

VectorXd descendingEigenvalues(const MatrixXd& gram) {
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eigen(gram, Eigen::EigenvaluesOnly);
  return eigen.eigenvalues().reverse();
}

// An eigenvalue below the solver's absolute accuracy (~n eps lambda_max) is numerically zero:
// its direction is noise, and dividing by its sigma would blow it up.
double zeroEigenvalueTolerance(const VectorXd& descending) {
  if (descending.size() == 0) return 0.0;
  return std::max(
      0.0, double(descending.size()) * std::numeric_limits<double>::epsilon() * descending(0));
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

// The HOSVD's first step: the mode spectra of the view, light and colour unfoldings.
struct ModeSpectra {
  Spectrum view, light, colour;
  double energy = 0;  // ||X||^2, the SE ratio's denominator
};

ModeSpectra modeSpectra(const lobe::Btf& btf, const Shape& s) {
  const ModeGrams g = modeGrams(btf, s);
  return {descendingSpectrum(g.view), descendingSpectrum(g.light), descendingSpectrum(g.colour),
          g.colour.trace()};
}

// Orthonormal (until rounded) factors of the view, light and colour modes: V x Rv, L x Rl, 3 x Rc.
struct ModeFactors {
  MatrixXd view, light, colour;
  int coreSlice() const { return int(view.cols() * light.cols() * colour.cols()); }
};

// Column t - t0 is texel t's coordinates X_t x_v F_v^T x_l F_l^T x_c F_c^T, entry
// p = (i Rl + j) Rc + cc for view, light and colour indices i, j, cc (the core slice's order).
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

// Y^T Y for the projected tensor Y (T x P): P x P, lower triangle.
MatrixXd projectedGram(const lobe::Btf& btf, const Shape& s, const ModeFactors& F) {
  const int P = F.coreSlice();
  return sumOverTexels(s.T, MatrixXd(MatrixXd::Zero(P, P)), [&](int t0, int t1, MatrixXd& G) {
    G.selfadjointView<Eigen::Lower>().rankUpdate(projectBlock(btf, s, F, t0, t1));
  });
}

// The texel mode, last in the sequentially truncated HOSVD: with the other factors fixed, the
// best texel factor and core are the truncated SVD of the projection Y = U S W^T (T x P):
// U_t = Y W_r S_r^-1 and G_(t) = S_r W_r^T. When T >= P, W and S come from the P x P Gram
// Y^T Y, so the cost is one pass for the Gram and one for U_t, never a T x T matrix.
struct TexelStep {
  MatrixXd texel;  // T x Rt, orthonormal columns (zero where sigma is numerically zero)
  MatrixXd core;   // Rt x P, the texel-mode unfolding G_(t)
};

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

enum class Mode { View, Light, Colour };

// One HOOI update (De Lathauwer et al. 2000, Alg. 4.2): with every other factor fixed and
// orthonormal, the best factor of `mode` is the leading left singular vectors of the partial
// projection Z = X x_{m != n} U_m^T, i.e. the top eigenvectors of Z_(n) Z_(n)^T.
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

double roundHalf(double x) {
  return double(float(Imath::half(float(x))));
}

void roundThroughHalf(MatrixXd& m) {
  m = m.unaryExpr([](double x) { return roundHalf(x); });
}

// Half overflows to inf past 65504. Data that large cannot be stored as half floats at all (the
// raw size assumes it can), so it is rejected rather than reconstructed as inf.
void requireHalfRange(const lobe::Btf& btf, const MatrixXd& m) {
  if (!m.allFinite())
    throw lobe::InputError("Tucker baseline of '" + btf.name +
                           "': values exceed the half-float range (65504); rescale the BTF");
}

double maxAbs(const MatrixXd& m) {
  return m.size() ? m.cwiseAbs().maxCoeff() : 0.0;
}

// The model is multilinear: scaling factor n by a_n and the core by 1 / prod a_n changes
// nothing but the magnitudes half floats must hold. Orthonormal factors have entries <= 1 while
// the core carries sigma_1 ~ ||X||, which overflows half first. Choosing every a_n so that all
// five largest magnitudes are equal (their geometric mean m) gives the widest range for given
// data, the Tucker form of the PCA baseline's even Sigma^(1/2) split.
void balanceMagnitudes(ModeFactors& F, MatrixXd& core, MatrixXd& texel) {
  const std::array<double, 4> f = {maxAbs(F.view), maxAbs(F.light), maxAbs(F.colour),
                                   maxAbs(texel)};
  const double g = maxAbs(core);
  if (g == 0.0 || std::any_of(f.begin(), f.end(), [](double x) { return x == 0.0; })) return;
  double logM = std::log(g);
  for (double x : f) logM += std::log(x);
  const double m = std::exp(logM / 5.0);
  std::array<double, 4> a{};
  for (std::size_t n = 0; n < f.size(); ++n) a[n] = m / f[n];
  F.view *= a[0];
  F.light *= a[1];
  F.colour *= a[2];
  texel *= a[3];
  core /= a[0] * a[1] * a[2] * a[3];
}

// B(:, r) = vec(G_r x_v U_v x_l U_l x_c U_c) in the BTF's order (v L + l) 3 + c: the basis
// ABRDF of texel rank r, so that texel t is reconstructed as B U_t(t, :)^T.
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

// Texel t's rows of X_(t), as doubles: n x K3.
MatrixXd texelRows(const lobe::Btf& btf, const Shape& s, int t0, int t1) {
  return Eigen::Map<const FloatRows>(btf.abrdf(t0), t1 - t0, s.K3()).cast<double>();
}

// The least-squares texel factor on the rounded basis, U_t = X_(t) B (B^T B)^-1, so rounding
// the other factors and the core costs as little error as it can. LDLT's solve zeroes the
// solution along a zero pivot, so a basis column that vanished gives zero, not inf.
MatrixXd refitTexelFactor(const lobe::Btf& btf, const Shape& s, const MatrixXd& B) {
  MatrixXd texel(s.T, B.cols());
  const Eigen::LDLT<MatrixXd> normal(B.transpose() * B);
  forEachBlock(s.T, [&](int t0, int t1) {
    const MatrixXd XB = texelRows(btf, s, t0, t1) * B;
    texel.middleRows(t0, t1 - t0) = normal.solve(XB.transpose()).transpose();
  });
  return texel;
}

void requireSettings(const TensorSettings& settings) {
  if (settings.hooiIterations < 0 || settings.maxCoreSlice < 1)
    throw lobe::InputError("Tucker baseline: hooiIterations must be >= 0 and maxCoreSlice >= 1");
}

// The fit at given (clamped) ranks: ST-HOSVD from the mode spectra, HOOI sweeps, half rounding
// of the mode factors and the core, the texel factor refitted and rounded; then reconstructed.
lobe::Btf reconstructWith(const lobe::Btf& btf, const Shape& s, const ModeSpectra& spectra,
                          const TuckerRanks& ranks, const TensorSettings& settings) {
  lobe::Btf out(btf.width(), btf.height(), btf.sampling());
  out.name = btf.name + " (Tucker, ranks " + std::to_string(ranks.view) + "x" +
             std::to_string(ranks.light) + "x" + std::to_string(ranks.colour) + "x" +
             std::to_string(ranks.texel) + ")";
  if (ranks.texel == 0) return out;  // the empty model: all zero

  ModeFactors F{spectra.view.vectors.leftCols(ranks.view),
                spectra.light.vectors.leftCols(ranks.light),
                spectra.colour.vectors.leftCols(ranks.colour)};
  TexelStep step = texelStep(btf, s, F, ranks.texel);
  for (int sweep = 0; sweep < settings.hooiIterations; ++sweep) {
    F.view = hooiFactor(btf, s, F, step.texel, Mode::View);
    F.light = hooiFactor(btf, s, F, step.texel, Mode::Light);
    F.colour = hooiFactor(btf, s, F, step.texel, Mode::Colour);
    step = texelStep(btf, s, F, ranks.texel);
  }

  balanceMagnitudes(F, step.core, step.texel);
  for (MatrixXd* m : {&F.view, &F.light, &F.colour, &step.core}) {
    roundThroughHalf(*m);
    requireHalfRange(btf, *m);
  }
  const MatrixXd B = basisOf(s, F, step.core);
  MatrixXd texel = refitTexelFactor(btf, s, B);
  roundThroughHalf(texel);
  requireHalfRange(btf, texel);

  forEachBlock(s.T, [&](int t0, int t1) {
    const MatrixXd rows = texel.middleRows(t0, t1 - t0) * B.transpose();  // n x K3
    Eigen::Map<FloatRows>(out.abrdf(t0), t1 - t0, s.K3()) = rows.cast<float>();
  });
  return out;
}

void requireCoreSlice(const TuckerRanks& ranks, const TensorSettings& settings) {
  const long P = long(ranks.view) * ranks.light * ranks.colour;
  if (P > settings.maxCoreSlice)
    throw lobe::InputError("Tucker core slice Rv*Rl*Rc = " + std::to_string(P) +
                           " exceeds the limit of " + std::to_string(settings.maxCoreSlice) +
                           " (TensorSettings::maxCoreSlice)");
}

// ---- Rank search -------------------------------------------------------------------------

// The ranks 1..8, then steps of ~25 % up to the cap (always included): the error is smooth in
// large ranks, where one more would cost a search step for a negligible gain.
std::vector<int> rankGrid(int cap) {
  std::vector<int> grid;
  for (int r = 1; r <= std::min(8, cap); ++r) grid.push_back(r);
  for (int r = 10; r < cap; r = (r * 5 + 3) / 4) grid.push_back(r);
  if (grid.empty() || grid.back() != cap) grid.push_back(cap);
  return grid;
}

std::size_t numbersOf(const Shape& s, const TuckerRanks& r) {
  return tensorBytes(s.T, s.V, s.L, r) / 2;
}

// The search box (Rv_max, Rl_max, Rc_max): every candidate lies inside it, so its factors are
// leading columns of the box's (the mode spectra are nested) and every candidate's projected Gram
// is a principal submatrix of the box's. Grown one rank at a time in the mode whose next
// eigenvalue (the energy that rank adds in that mode alone) is largest, while the core slice
// stays within maxCoreSlice, a rank-1 texel mode still fits the budget, and the eigenvalue is not
// numerically zero.
TuckerRanks searchBox(const Shape& s, const ModeSpectra& sp, std::size_t numbers, int maxSlice) {
  TuckerRanks box{1, 1, 1, 1};
  if (numbersOf(s, box) > numbers) return {};
  const std::array<const Spectrum*, 3> spectrum = {&sp.view, &sp.light, &sp.colour};
  for (;;) {
    std::array<int*, 3> rank = {&box.view, &box.light, &box.colour};
    int best = -1;
    double bestValue = 0;
    for (int n = 0; n < 3; ++n) {
      const VectorXd& values = spectrum[std::size_t(n)]->values;
      const int r = *rank[std::size_t(n)];
      if (r >= values.size() || !(values(r) > zeroEigenvalueTolerance(values))) continue;
      TuckerRanks grown = box;
      ++*(n == 0 ? &grown.view : n == 1 ? &grown.light : &grown.colour);
      if (long(grown.view) * grown.light * grown.colour > maxSlice) continue;
      if (numbersOf(s, grown) > numbers) continue;
      if (best < 0 || values(r) > bestValue) best = n, bestValue = values(r);
    }
    if (best < 0) return box;
    ++*rank[std::size_t(best)];
  }
}

// The projected tensor of the search box, Y (T x P_box), held as whichever side is smaller:
// Y itself when T < P_box (T P_box < P_box^2 numbers), else its P_box x P_box Gram.
class BoxProjection {
 public:
  BoxProjection(const lobe::Btf& btf, const Shape& s, const ModeSpectra& sp, const TuckerRanks& box)
      : box_(box), T_(s.T) {
    const ModeFactors F{sp.view.vectors.leftCols(box.view), sp.light.vectors.leftCols(box.light),
                        sp.colour.vectors.leftCols(box.colour)};
    if (s.T < F.coreSlice()) {
      Y_.resize(s.T, F.coreSlice());
      forEachBlock(s.T, [&](int t0, int t1) {
        Y_.middleRows(t0, t1 - t0) = projectBlock(btf, s, F, t0, t1).transpose();
      });
    } else {
      gram_ = projectedGram(btf, s, F);
      gram_.triangularView<Eigen::StrictlyUpper>() = gram_.transpose();
    }
  }

  // The nonzero spectrum (descending) of the candidate's projected Gram and its trace.
  std::pair<VectorXd, double> spectrum(const TuckerRanks& r) const {
    std::vector<int> index;
    for (int i = 0; i < r.view; ++i)
      for (int j = 0; j < r.light; ++j)
        for (int cc = 0; cc < r.colour; ++cc)
          index.push_back((i * box_.light + j) * box_.colour + cc);
    if (gram_.size()) {
      const MatrixXd G = gram_(index, index);
      return {descendingEigenvalues(G), G.trace()};
    }
    const MatrixXd Yc = Y_(Eigen::all, index);
    const MatrixXd G =
        Yc.cols() <= T_ ? MatrixXd(Yc.transpose() * Yc) : MatrixXd(Yc * Yc.transpose());
    return {descendingEigenvalues(G), G.trace()};
  }

 private:
  TuckerRanks box_;
  int T_;
  MatrixXd Y_, gram_;
};

// Branch and bound over the grid of (Rv, Rl, Rc) inside the box, each with the largest Rt that
// fits the budget. A candidate's exact error before half rounding (texel mode last) is
// ||X||^2 - (sum of its Gram's Rt largest eigenvalues). Two lower bounds on it cost no
// eigensolve: ||X||^2 - trace (what the view, light and colour truncation alone discards), and
// ||X||^2 - the box's Rt largest eigenvalues (Ky Fan: a principal submatrix's k largest
// eigenvalues sum to no more than the whole matrix's). Candidates are taken in order of the
// bound and the search stops once the bound exceeds the best error found.
TuckerRanks searchRanks(const lobe::Btf& btf, const Shape& s, const ModeSpectra& sp,
                        std::size_t numbers, const TensorSettings& settings) {
  const TuckerRanks box = searchBox(s, sp, numbers, settings.maxCoreSlice);
  if (box.texel == 0) return {};
  const BoxProjection projection(btf, s, sp, box);
  const VectorXd boxValues = projection.spectrum(box).first;
  std::vector<double> kyFan(std::size_t(boxValues.size()) + 1, 0.0);  // sums of the r largest
  for (Eigen::Index r = 0; r < boxValues.size(); ++r)
    kyFan[std::size_t(r) + 1] = kyFan[std::size_t(r)] + std::max(0.0, boxValues(r));

  struct Candidate {
    TuckerRanks ranks;
    double lowerBound;
  };
  std::vector<Candidate> candidates;
  const double E = sp.energy;
  for (int Rc = 1; Rc <= box.colour; ++Rc)
    for (int Rv : rankGrid(box.view))
      for (int Rl : rankGrid(box.light)) {
        TuckerRanks r{Rv, Rl, Rc, 0};
        const std::size_t P = std::size_t(Rv) * Rl * Rc;
        const std::size_t fixed = numbersOf(s, r);
        if (fixed + s.T + P > numbers) continue;
        r.texel = int(std::min({std::size_t(s.T), P, (numbers - fixed) / (s.T + P)}));
        const double bound = kyFan[std::min(std::size_t(r.texel), kyFan.size() - 1)];
        candidates.push_back({r, E - bound});  // the trace bound is applied when it is known
      }
  std::sort(candidates.begin(), candidates.end(), [&](const Candidate& x, const Candidate& y) {
    return x.lowerBound < y.lowerBound ||
           (x.lowerBound == y.lowerBound && numbersOf(s, x.ranks) < numbersOf(s, y.ranks));
  });

  const double tie = kTieRelative * E;
  TuckerRanks best{};
  double bestError = E;  // the empty model
  for (const Candidate& c : candidates) {
    if (c.lowerBound > bestError + tie) break;
    const auto [values, trace] = projection.spectrum(c.ranks);
    if (E - trace > bestError + tie) continue;
    std::vector<double> kept(1, 0.0);  // kept[r]: the energy of the r largest texel components
    for (int i = 0; i < std::min<int>(c.ranks.texel, int(values.size())); ++i)
      kept.push_back(kept.back() + std::max(0.0, values(i)));
    const double error = std::max(0.0, E - kept.back());
    // Fewer texel ranks whose error ties with the most that fit are the same model for fewer
    // bytes (beyond the data's texel rank, the extra columns would hold rounding noise).
    TuckerRanks r = c.ranks;
    r.texel = 0;
    while (E - kept[std::size_t(r.texel)] > error + tie) ++r.texel;
    if (r.texel == 0) continue;  // no better than the empty model
    const bool better = error < bestError - tie ||
                        (error <= bestError + tie && numbersOf(s, r) < numbersOf(s, best));
    if (better) best = r, bestError = error;
  }
  return best;
}

}  // namespace

std::size_t tensorBytes(int texels, int views, int lights, const TuckerRanks& r) {
  const std::size_t T = std::size_t(texels), V = std::size_t(views), L = std::size_t(lights);
  const std::size_t Rv = std::size_t(r.view), Rl = std::size_t(r.light), Rc = std::size_t(r.colour),
                    Rt = std::size_t(r.texel);
  return 2 *
         (V * Rv + L * Rl + std::size_t(lobe::Btf::kChannels) * Rc + T * Rt + Rv * Rl * Rc * Rt);
}

TuckerRanks clampTuckerRanks(const lobe::Btf& btf, TuckerRanks r) {
  if (r.view < 0 || r.light < 0 || r.colour < 0 || r.texel < 0)
    throw lobe::InputError("Tucker ranks must be >= 0, got " + std::to_string(r.view) + "x" +
                           std::to_string(r.light) + "x" + std::to_string(r.colour) + "x" +
                           std::to_string(r.texel));
  if (btf.texelCount() <= 0 || btf.pairCount() <= 0)
    throw lobe::InputError("cannot fit a Tucker model to an empty BTF '" + btf.name + "'");
  const Shape s = shapeOf(btf);
  r.view = std::min(r.view, s.V);
  r.light = std::min(r.light, s.L);
  r.colour = std::min(r.colour, lobe::Btf::kChannels);
  const long P = long(r.view) * r.light * r.colour;  // <= K3, which fits an int
  r.texel = int(std::min<long>({long(r.texel), long(s.T), P}));
  if (r.view == 0 || r.light == 0 || r.colour == 0 || r.texel == 0) return {};
  return r;
}

TuckerRanks tensorRanksForBytes(const lobe::Btf& btf, std::size_t bytes,
                                const TensorSettings& settings) {
  requireSettings(settings);
  clampTuckerRanks(btf, {});  // rejects an empty BTF
  const Shape s = shapeOf(btf);
  return searchRanks(btf, s, modeSpectra(btf, s), bytes / 2, settings);
}

lobe::Btf tensorReconstruct(const lobe::Btf& btf, const TuckerRanks& ranks,
                            const TensorSettings& settings) {
  requireSettings(settings);
  const TuckerRanks r = clampTuckerRanks(btf, ranks);
  requireCoreSlice(r, settings);
  const Shape s = shapeOf(btf);
  return reconstructWith(btf, s, modeSpectra(btf, s), r, settings);
}

namespace {

TensorResult measure(const lobe::Btf& btf, const lobe::Btf& approximation,
                     const TuckerRanks& ranks) {
  const lobe::metrics::ErrorSums sums = lobe::metrics::compare(btf, approximation);
  TensorResult result;
  result.ranks = ranks;
  result.bytes =
      tensorBytes(btf.texelCount(), btf.sampling().viewCount(), btf.sampling().lightCount(), ranks);
  result.seRatioPercent = lobe::metrics::seRatioPercent(sums);
  result.psnrDb = lobe::metrics::psnrDb(sums);
  result.compressionRatio = lobe::metrics::compressionRatio(btf.rawBytesHalf(), result.bytes);
  return result;
}

}  // namespace

TensorResult evaluateTensor(const lobe::Btf& btf, const TuckerRanks& ranks,
                            const TensorSettings& settings) {
  requireSettings(settings);
  const TuckerRanks r = clampTuckerRanks(btf, ranks);
  return measure(btf, tensorReconstruct(btf, r, settings), r);
}

TensorResult evaluateTensorForBytes(const lobe::Btf& btf, std::size_t bytes,
                                    const TensorSettings& settings) {
  requireSettings(settings);
  clampTuckerRanks(btf, {});
  const Shape s = shapeOf(btf);
  const ModeSpectra spectra = modeSpectra(btf, s);
  const TuckerRanks r = searchRanks(btf, s, spectra, bytes / 2, settings);
  return measure(btf, reconstructWith(btf, s, spectra, r, settings), r);
}

}  // namespace lobe::baseline
