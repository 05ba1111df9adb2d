#include "lobe/baseline/TensorBaseline.h"

#include <Imath/half.h>
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "TuckerDecomposition.h"
#include "lobe/metrics/Metrics.h"
#include "lobe/util/Error.h"

namespace lobe::baseline {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using FloatRows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Candidates whose pre-rounding errors differ by less than this fraction of ||X||^2 are a tie,
// broken by fewer bytes: 2^-22 is the squared unit roundoff of half (2^-11), the relative error
// that storing each number as half adds anyway, so a smaller gain is not worth bytes.
constexpr double kTieRelative = 0x1p-22;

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
