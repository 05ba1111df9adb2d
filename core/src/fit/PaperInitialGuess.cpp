#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "InitialGuessStrategies.h"
#include "PaperFactorSearch.h"
#include "lobe/model/SrbfReference.h"

namespace lobe {
namespace {

using Eigen::Vector3d;
using namespace paper;

// InitialGuessMethod::Paper: section 6.1, one variate at a time.
//
// Measured pairs form a light x view grid (k = v * nL + l). Grouped by view, a
// texel's ABRDF is nV univariate functions of the light; grouped by light, nL
// functions of the view. Both orders are run and the one of lower E_err kept
// (section 6.1 suggests brute force over the order for a few variables).
//
// Stage 1, the inner direction: the functions are fitted with J scattered SRBF
// terms whose centres and bandwidths are shared by all groups, while each group
// keeps its own RGB coefficients (section 6.1, after Tsai & Shih 2006). Within a
// group every variate that depends on the inner direction (Eq. 12: alpha_1 != 0
// for the light) is a function of it, so a term is the product of a lobe's
// inner-dependent factors: halfway and light under the section 6.1 alphas, either
// of which may come out flat (lambda 0). Terms are placed one at a time by matching
// pursuit: centres at the psi of the largest residuals and at the normal, a
// bandwidth grid, then a compass search; after each term all per-group
// coefficients are re-solved by least squares.
//
// Stage 2, the group direction: term j's coefficients c_j are a function of the
// group variate alone (view for the by-view order). Two readings, the better by
// E_err kept: (a) one factor and an RGB amplitude per term, which gives J products
// as Eq. (8) has; (b) the recursion as the paper states it, the J functions fitted
// together by factors whose centres and bandwidths are shared by all functions,
// whose J x J products (term x factor) are cut back to J by orthogonal matching
// pursuit over these and (a)'s products.
//
// Then the variates fitted by neither stage (random extra alphas, n > 3) start
// flat, centred where the lobe peaks; mu is re-solved by bounded least squares over
// all pairs; and stage 2 is repeated twice in the model's own error norm
// (backfitting), one lobe at a time.
//
// Where this departs from the paper, and why:
// - The halfway variate cannot be grouped on its own: l and v together fix h, so
//   "one function per value of the other variables" would hold one sample each.
//   It is fitted inside stage 1, as a function of the light for each view.
// - The recursion's products outnumber J; they are cut back to J (reading b), or
//   each term keeps a single factor (reading a).
// - Stage 2 fits each coefficient function in stage 1's norm and ignores the cross
//   terms between lobes; the final least squares and the backfitting account for
//   them. The paper says nothing about either.
// - Extra variates have no direction of the grid to themselves, so they start flat.
// - Stage 1 scores candidates on every s-th group (about kScoringPairs
//   pairs); the coefficient solves use all pairs.

// Stage-1 candidates are scored on every s-th group (all of its pairs: the sharing
// is across groups), s chosen so that about kScoringPairs pairs are scored; the
// bandwidths tried before the local refinement are kBandwidthGrid.
// Inner-dependent variates searched in stage 1: two, halfway and light (or view);
// more would multiply the candidate grid for little gain at the start.
constexpr int kStageOneVariates = 2;
// Shared group factors of stageTwoShared: J, at most this many (the pursuit's
// dictionary has J x (this + 1) products).
constexpr int kSharedFactors = 8;
// Backfitting sweeps of stage 2 in the model's error norm (VariateAtATime::backfit).
constexpr int kBackfitSweeps = 2;
// |alpha| at most this counts as zero: a variate with alpha_1 = 0 does not depend on
// the light (alpha_2 = 0: on the view). The section 6.1 alphas are exact zeros.
constexpr double kAlphaZero = 1e-12;

// The per-texel inputs shared by both orders of the scheme.
struct PaperInputs {
  const FitSettings& settings;
  ParameterLayout L;
  const std::vector<double>& alphas;
  double bMax;
  int nL, nV, K;
  Eigen::MatrixXd target;  // K x 3, in the Sampling's pair order
  Eigen::VectorXd weight;  // w_k of Eq. (10)
  std::vector<std::vector<Vector3d>> psi;

  PaperInputs(const Btf& btf, int texel, const FitSettings& s, const std::vector<double>& a,
              double b)
      : settings(s),
        L(s.layout()),
        alphas(a),
        bMax(b),
        nL(btf.sampling().lightCount()),
        nV(btf.sampling().viewCount()),
        K(btf.pairCount()),
        target(targetOf(btf, texel)),
        weight(K),
        psi(L.Np, std::vector<Vector3d>(K)) {
    const Sampling& S = btf.sampling();
    for (int n = 0; n < L.Np; ++n)
      for (int k = 0; k < K; ++k)
        psi[n][k] = model::psi(a[2 * n], a[2 * n + 1], S.light(k).w, S.view(k).w);
    for (int k = 0; k < K; ++k) weight[k] = S.weight(k);
  }
};

// One order of the scheme. With groupByView the data are nV functions of the
// light (stage 1: light-dependent variates; stage 2: the view variate); without,
// nL functions of the view (stage 1: view-dependent variates; stage 2: the
// light variate). All work is done on the pairs permuted group-major, so that a
// group's pairs are contiguous; sums over all pairs do not depend on the order.
class VariateAtATime {
 public:
  VariateAtATime(const PaperInputs& in, bool groupByView)
      : in_(in),
        s_(in.settings),
        L_(in.L),
        nGroups_(groupByView ? in.nV : in.nL),
        nInner_(groupByView ? in.nL : in.nV),
        K_(in.K),
        flat_(std::clamp(0.0, s_.lambdaLower(), s_.lambdaMax)),
        target_(K_, 3),
        w_(K_),
        psi_(L_.Np, std::vector<Vector3d>(K_)) {
    for (int g = 0, p = 0; g < nGroups_; ++g)
      for (int i = 0; i < nInner_; ++i, ++p) {
        const int k = groupByView ? g * in.nL + i : i * in.nL + g;  // k = v * nL + l
        target_.row(p) = in.target.row(k);
        w_[p] = in.weight[k];
        for (int n = 0; n < L_.Np; ++n) psi_[n][p] = in.psi[n][k];
      }
    // A variate depends on the inner direction unless that direction's alpha is 0.
    const int innerAlpha = groupByView ? 0 : 1;
    for (int n = 0; n < L_.Np; ++n) {
      const bool innerFree = std::abs(in.alphas[2 * n + innerAlpha]) <= kAlphaZero;
      if (!innerFree && int(innerVariates_.size()) < kStageOneVariates) innerVariates_.push_back(n);
      if (innerFree && groupVariate_ < 0) groupVariate_ = n;
    }
    const int stride = std::max(1, (K_ + kScoringPairs - 1) / kScoringPairs);
    for (int g = 0; g < nGroups_; g += stride) scoringGroups_.push_back(g);

    stageOne();
    const std::vector<Pick> own = stageTwo();
    assemble(own);
    if (groupVariate_ >= 0) {
      const auto lobes = lobes_;
      const Eigen::MatrixXd G = G_, mu = mu_;
      const double error = error_;
      assemble(stageTwoShared(own));
      if (!(error_ < error)) lobes_ = lobes, G_ = G, mu_ = mu, error_ = error;
      for (int sweep = 0; sweep < kBackfitSweeps; ++sweep) backfit();
    }
  }

  double error() const { return error_; }  // E_err of Eq. (10) at the guess

  void write(double* x) const {
    for (int j = 0; j < L_.J; ++j) {
      for (int c = 0; c < 3; ++c) x[L_.mu(j, c)] = mu_(j, c);
      for (int n = 0; n < L_.Np; ++n) {
        for (int a = 0; a < 3; ++a) x[L_.xi(j, n) + a] = lobes_[j][n].xi[a];
        x[L_.lambda(j, n)] = lobes_[j][n].lambda;
      }
    }
    for (int i = 0; i < 2 * L_.Np; ++i) x[L_.alphaOffset() + i] = in_.alphas[i];
  }

 private:
  // The product of a stage-1 term's factors (its inner-dependent part) at pair p.
  double innerValue(const std::vector<Factor>& f, int p) const {
    double e = 0.0;
    for (std::size_t m = 0; m < f.size(); ++m)
      e += factorExponent(f[m], psi_[innerVariates_[m]][p]);
    return productValue(e);
  }

  // Energy of the residual explained by one stage-1 term with a free RGB
  // coefficient per group: sum_g |<h, r>_g|^2 / <h, h>_g over the scoring groups.
  // On the arrays of scoring_, so that it runs as a few vectorised passes.
  double stageOneGain(const std::vector<Factor>& f) const {
    Scoring& sc = scoring_;
    sc.e.setZero();
    for (std::size_t m = 0; m < f.size(); ++m) {
      const Vector3d& xi = f[m].xi;
      sc.e += f[m].lambda * model::cosinesMinusOne(sc.x[m], sc.y[m], sc.z[m], xi);
    }
    sc.h = model::productValues(sc.e);  // Eq. (4)
    sc.wh = sc.w * sc.h;
    double gain = 0.0;
    for (int q = 0; q < int(scoringGroups_.size()); ++q) {
      const auto wh = sc.wh.segment(q * nInner_, nInner_);
      const double hh = (wh * sc.h.segment(q * nInner_, nInner_)).sum();
      double hr2 = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double hr = (wh * sc.residual.col(c).segment(q * nInner_, nInner_)).sum();
        hr2 += hr * hr;
      }
      if (hh > 0.0) gain += hr2 / hh;
    }
    return gain;
  }

  // Stage 1: J terms, one at a time (matching pursuit): candidate centres at the
  // psi directions of the largest residuals and at the normal, a bandwidth grid
  // per variate, compass refinement (searchFactors), then every group's
  // coefficients re-solved by least squares.
  void stageOne() {
    const int m = int(innerVariates_.size());
    Eigen::MatrixXd residual = target_;
    innerColumns_.resize(K_, L_.J);
    coefficients_.assign(nGroups_, Eigen::MatrixXd());
    std::vector<int> scoring;
    for (int g : scoringGroups_)
      for (int i = 0; i < nInner_; ++i) scoring.push_back(g * nInner_ + i);
    const int S = int(scoring.size());
    Scoring& sc = scoring_;
    sc.x.assign(m, Eigen::ArrayXd(S));
    sc.y = sc.x;
    sc.z = sc.x;
    sc.w.resize(S);
    sc.residual.resize(S, 3);
    sc.e.resize(S);
    for (int q = 0; q < S; ++q) {
      for (int i = 0; i < m; ++i) {
        const Vector3d& psi = psi_[innerVariates_[i]][scoring[q]];
        sc.x[i][q] = psi.x(), sc.y[i][q] = psi.y(), sc.z[i][q] = psi.z();
      }
      sc.w[q] = w_[scoring[q]];
    }
    int combos = 1;
    for (int i = 0; i < m; ++i) combos *= int(kBandwidthGrid.size());

    for (int j = 0; j < L_.J; ++j) {
      for (int q = 0; q < S; ++q) sc.residual.row(q) = residual.row(scoring[q]).array();
      std::vector<double> energy(scoring.size());
      for (std::size_t q = 0; q < scoring.size(); ++q)
        energy[q] = w_[scoring[q]] * residual.row(scoring[q]).squaredNorm();
      std::vector<std::vector<Vector3d>> centres{std::vector<Vector3d>(m, Vector3d::UnitZ())};
      for (int q : largest(energy, kPeakCandidates)) {
        std::vector<Vector3d> c(m);
        for (int i = 0; i < m; ++i) c[i] = safeNormalised(psi_[innerVariates_[i]][scoring[q]]);
        centres.push_back(c);
      }
      std::vector<std::vector<Factor>> candidates;
      for (const auto& c : centres)
        for (int combo = 0; combo < combos; ++combo) {
          std::vector<Factor> f(m);
          for (int i = 0, code = combo; i < m; ++i, code /= int(kBandwidthGrid.size()))
            f[i] = Factor{c[i], clampLambda(kBandwidthGrid[code % kBandwidthGrid.size()])};
          candidates.push_back(f);
        }
      const std::vector<Factor> fallback(m, Factor{Vector3d::UnitZ(), clampLambda(1.0)});
      const std::vector<Factor> best =
          searchFactors(candidates, flat_, fallback, s_,
                        [&](const std::vector<Factor>& f) { return stageOneGain(f); });
      innerPart_.push_back(best);
      for (int p = 0; p < K_; ++p) innerColumns_(p, j) = innerValue(best, p);
      for (int g = 0; g < nGroups_; ++g) {
        const auto H = innerColumns_.block(g * nInner_, 0, nInner_, j + 1);
        const auto T = target_.middleRows(g * nInner_, nInner_);
        coefficients_[g] = weightedLeastSquares(H, w_.segment(g * nInner_, nInner_), T);
        residual.middleRows(g * nInner_, nInner_) = T - H * coefficients_[g];
      }
    }
  }

  // The best group-variate factor and RGB amplitude for data a_g / b_g in the
  // weights b_g: maximises |sum_g G_g a_g|^2 / sum_g G_g^2 b_g, G_g the factor
  // at group g's direction. Candidates: `current`, and the normal and the groups
  // of largest |a_g|^2 / b_g, each over the bandwidth grid.
  Factor fitGroupFactor(const std::vector<Vector3d>& a, const std::vector<double>& b,
                        const Factor& current, Vector3d& amplitude) const {
    auto sums = [&](const Factor& f, double& GG, Vector3d& Ga) {
      GG = 0.0;
      Ga.setZero();
      for (int g = 0; g < nGroups_; ++g) {
        const double G = productValue(factorExponent(f, groupDirection(g)));
        GG += G * G * b[g];
        Ga += G * a[g];
      }
    };
    auto gain = [&](const std::vector<Factor>& f) {
      double GG;
      Vector3d Ga;
      sums(f[0], GG, Ga);
      return GG > 0.0 ? Ga.squaredNorm() / GG : 0.0;
    };
    std::vector<double> energy(nGroups_);
    for (int g = 0; g < nGroups_; ++g) energy[g] = b[g] > 0.0 ? a[g].squaredNorm() / b[g] : 0.0;
    std::vector<Vector3d> centres{Vector3d::UnitZ()};
    for (int g : largest(energy, kPeakCandidates))
      centres.push_back(safeNormalised(groupDirection(g)));
    std::vector<std::vector<Factor>> candidates{{current}};
    for (const Vector3d& xi : centres)
      for (double lambda : kBandwidthGrid) candidates.push_back({Factor{xi, clampLambda(lambda)}});
    const Factor best = searchFactors(candidates, flat_, {current}, s_, gain)[0];
    double GG;
    Vector3d Ga;
    sums(best, GG, Ga);
    amplitude = GG > 0.0 ? Vector3d(Ga / GG) : Vector3d::Zero();
    return best;
  }

  // A lobe of the guess: stage-1 term `term` times a group factor, and amplitude.
  struct Pick {
    int term;
    Factor group;
    Vector3d amplitude;
  };

  // Term j's data for stage 2: per group, a_g = b_g c_j(g) and the weight b_g =
  // sum_i w_p h_pj^2 (the term's energy there), so that sum_g b_g |c_j(g) - x_g|^2
  // is stage 1's error norm.
  void termData(int j, std::vector<Vector3d>& a, std::vector<double>& b) const {
    a.resize(nGroups_);
    b.resize(nGroups_);
    for (int g = 0; g < nGroups_; ++g) {
      const auto h = innerColumns_.col(j).segment(g * nInner_, nInner_);
      b[g] = (w_.segment(g * nInner_, nInner_).array() * h.array().square()).sum();
      a[g] = b[g] * coefficients_[g].row(j).transpose();
    }
  }

  // Stage 2, one factor per term: term j's group coefficients c_j(g), now a
  // function of the group variate alone, as one factor times an RGB amplitude.
  std::vector<Pick> stageTwo() const {
    std::vector<Pick> picks;
    for (int j = 0; j < L_.J; ++j) {
      std::vector<Vector3d> a;
      std::vector<double> b;
      termData(j, a, b);
      Pick pick{j, Factor{Vector3d::UnitZ(), flat_}, Vector3d::Zero()};
      if (groupVariate_ >= 0) {
        pick.group =
            fitGroupFactor(a, b, Factor{Vector3d::UnitZ(), clampLambda(1.0)}, pick.amplitude);
      } else {
        double B = 0.0;
        Vector3d A = Vector3d::Zero();
        for (int g = 0; g < nGroups_; ++g) B += b[g], A += a[g];
        pick.amplitude = B > 0.0 ? Vector3d(A / B) : Vector3d::Zero();
      }
      picks.push_back(pick);
    }
    return picks;
  }

  // Stage 2 as the paper states it: the J coefficient functions c_j(g) fitted
  // together with J group factors whose centres and bandwidths are shared by all
  // functions (matching pursuit, as in stage 1). The expansion has J x J products
  // term x factor; J are kept, chosen by orthogonal matching pursuit on the data
  // from those products and the terms' own stage-2 factors (`own`).
  std::vector<Pick> stageTwoShared(const std::vector<Pick>& own) const {
    const int J = L_.J;
    std::vector<std::vector<Vector3d>> c(J), r(J);
    std::vector<std::vector<double>> b(J);
    for (int j = 0; j < J; ++j) {
      std::vector<Vector3d> a;
      termData(j, a, b[j]);
      c[j].resize(nGroups_);
      for (int g = 0; g < nGroups_; ++g)
        c[j][g] = b[j][g] > 0.0 ? Vector3d(a[g] / b[j][g]) : Vector3d::Zero();
      r[j] = c[j];
    }
    std::vector<Factor> shared;
    Eigen::MatrixXd F(nGroups_, 0);  // the shared factors at the groups
    for (int f = 0; f < std::min(J, kSharedFactors); ++f) {
      auto gain = [&](const std::vector<Factor>& x) {
        Eigen::VectorXd G(nGroups_);
        for (int g = 0; g < nGroups_; ++g)
          G[g] = productValue(factorExponent(x[0], groupDirection(g)));
        double total = 0.0;
        for (int j = 0; j < J; ++j) {
          double GG = 0.0;
          Vector3d Gr = Vector3d::Zero();
          for (int g = 0; g < nGroups_; ++g) {
            GG += b[j][g] * G[g] * G[g];
            Gr += b[j][g] * G[g] * r[j][g];
          }
          if (GG > 0.0) total += Gr.squaredNorm() / GG;
        }
        return total;
      };
      std::vector<double> energy(nGroups_, 0.0);
      for (int j = 0; j < J; ++j)
        for (int g = 0; g < nGroups_; ++g) energy[g] += b[j][g] * r[j][g].squaredNorm();
      std::vector<Vector3d> centres{Vector3d::UnitZ()};
      for (int g : largest(energy, kPeakCandidates))
        centres.push_back(safeNormalised(groupDirection(g)));
      std::vector<std::vector<Factor>> candidates;
      for (const Vector3d& xi : centres)
        for (double lambda : kBandwidthGrid)
          candidates.push_back({Factor{xi, clampLambda(lambda)}});
      shared.push_back(searchFactors(candidates, flat_,
                                     {Factor{Vector3d::UnitZ(), clampLambda(1.0)}}, s_, gain)[0]);
      F.conservativeResize(nGroups_, f + 1);
      for (int g = 0; g < nGroups_; ++g)
        F(g, f) = productValue(factorExponent(shared.back(), groupDirection(g)));
      for (int j = 0; j < J; ++j) {
        Eigen::MatrixXd C(nGroups_, 3);
        for (int g = 0; g < nGroups_; ++g) C.row(g) = c[j][g].transpose();
        const Eigen::VectorXd wj = Eigen::Map<const Eigen::VectorXd>(b[j].data(), nGroups_);
        const Eigen::MatrixXd R = C - F * weightedLeastSquares(F, wj, C);
        for (int g = 0; g < nGroups_; ++g) r[j][g] = R.row(g).transpose();
      }
    }
    // The dictionary: every term times every shared factor and its own factor.
    std::vector<Pick> dictionary;
    for (int j = 0; j < J; ++j) {
      for (const Factor& f : shared) dictionary.push_back({j, f, Vector3d::Zero()});
      dictionary.push_back({j, own[j].group, Vector3d::Zero()});
    }
    // The pursuit runs on the scoring groups (memory and time are D x their pairs);
    // assemble() re-solves mu on all pairs.
    const int D = int(dictionary.size()), P = int(scoringGroups_.size()) * nInner_;
    Eigen::MatrixXd columns(P, D), target(P, 3);
    Eigen::VectorXd w(P);
    for (int q = 0, row = 0; q < int(scoringGroups_.size()); ++q)
      for (int i = 0, p = scoringGroups_[q] * nInner_; i < nInner_; ++i, ++p, ++row) {
        target.row(row) = target_.row(p);
        w[row] = w_[p];
      }
    for (int d = 0; d < D; ++d)
      for (int q = 0, row = 0; q < int(scoringGroups_.size()); ++q) {
        const int g = scoringGroups_[q];
        const double G = productValue(factorExponent(dictionary[d].group, groupDirection(g)));
        for (int i = 0; i < nInner_; ++i, ++row)
          columns(row, d) = innerColumns_(g * nInner_ + i, dictionary[d].term) * G;
      }
    const Eigen::VectorXd norms =
        (w.asDiagonal() * columns.cwiseAbs2()).colwise().sum().transpose();
    std::vector<int> chosen;
    std::vector<bool> used(D, false);
    Eigen::MatrixXd residual = target, C;
    for (int step = 0; step < J; ++step) {
      const Eigen::MatrixXd corr = columns.transpose() * (w.asDiagonal() * residual);  // D x 3
      int best = -1;
      double bestScore = -1.0;
      for (int d = 0; d < D; ++d) {
        if (used[d]) continue;
        const double score = norms[d] > 0.0 ? corr.row(d).squaredNorm() / norms[d] : 0.0;
        if (score > bestScore) bestScore = score, best = d;
      }
      used[best] = true;
      chosen.push_back(best);
      Eigen::MatrixXd Gs(P, step + 1);
      for (int q = 0; q <= step; ++q) Gs.col(q) = columns.col(chosen[q]);
      C = weightedLeastSquares(Gs, w, target);
      residual = target - Gs * C;
    }
    std::vector<Pick> picks;
    for (int q = 0; q < J; ++q) {
      Pick pick = dictionary[chosen[q]];
      pick.amplitude = C.row(q).transpose();
      picks.push_back(pick);
    }
    return picks;
  }

  // The lobes of Eq. (8)/(11) from the two stages; the remaining variates start
  // flat, centred where the lobe peaks. mu: the stage-2 amplitudes, replaced by
  // the bounded least-squares solution over all pairs when that is better.
  void assemble(const std::vector<Pick>& picks) {
    lobes_.assign(L_.J, std::vector<Factor>(L_.Np));
    for (int j = 0; j < L_.J; ++j) {
      const Pick& pick = picks[j];
      int peak = 0;
      double top = -std::numeric_limits<double>::infinity();
      for (int p = 0; p < K_; ++p) {
        // compared in log space
        double e = std::log(std::max(innerColumns_(p, pick.term), 1e-300));
        if (groupVariate_ >= 0) e += factorExponent(pick.group, psi_[groupVariate_][p]);
        if (e > top) top = e, peak = p;
      }
      for (int n = 0; n < L_.Np; ++n) lobes_[j][n] = Factor{safeNormalised(psi_[n][peak]), flat_};
      for (std::size_t m = 0; m < innerVariates_.size(); ++m)
        lobes_[j][innerVariates_[m]] = innerPart_[pick.term][m];
      if (groupVariate_ >= 0) lobes_[j][groupVariate_] = pick.group;
    }
    G_.resize(K_, L_.J);
    for (int j = 0; j < L_.J; ++j) updateColumn(j);
    mu_.resize(L_.J, 3);
    for (int j = 0; j < L_.J; ++j)
      for (int c = 0; c < 3; ++c)
        mu_(j, c) = std::clamp(picks[j].amplitude[c], s_.muLower(in_.bMax), in_.bMax);
    error_ = errorOf(mu_);
    resolveMu();
  }

  // Stage 2 again in the model's own error norm (backfitting): for each lobe, with
  // the others fixed, refit its group factor and amplitude to what they leave
  // unexplained, then re-solve all mu. Stage 2 proper ignores the lobes' cross
  // terms; this accounts for them. A sweep that raises E_err (possible only
  // through the |mu| clamp) is undone.
  void backfit() {
    const auto lobes = lobes_;
    const Eigen::MatrixXd G = G_, mu = mu_;
    const double error = error_;
    Eigen::MatrixXd model = G_ * mu_;
    for (int j = 0; j < L_.J; ++j) {
      std::vector<Vector3d> a(nGroups_, Vector3d::Zero());
      std::vector<double> b(nGroups_, 0.0);
      for (int g = 0; g < nGroups_; ++g)
        for (int i = 0, p = g * nInner_; i < nInner_; ++i, ++p) {
          double e = 0.0;  // lobe j without its group factor
          for (int n = 0; n < L_.Np; ++n)
            if (n != groupVariate_) e += factorExponent(lobes_[j][n], psi_[n][p]);
          const double h = productValue(e);
          const Vector3d r = target_.row(p).transpose() - model.row(p).transpose() +
                             G_(p, j) * mu_.row(j).transpose();
          a[g] += w_[p] * h * r;
          b[g] += w_[p] * h * h;
        }
      Vector3d amplitude;
      lobes_[j][groupVariate_] = fitGroupFactor(a, b, lobes_[j][groupVariate_], amplitude);
      model -= G_.col(j) * mu_.row(j);
      updateColumn(j);
      mu_.row(j) = amplitude.cwiseMax(s_.muLower(in_.bMax)).cwiseMin(in_.bMax).transpose();
      model += G_.col(j) * mu_.row(j);
    }
    error_ = errorOf(mu_);
    resolveMu();
    if (error_ > error) lobes_ = lobes, G_ = G, mu_ = mu, error_ = error;
  }

  // Column j of G_: lobe j at every pair, Eq. (4).
  void updateColumn(int j) {
    for (int p = 0; p < K_; ++p) {
      double e = 0.0;
      for (int n = 0; n < L_.Np; ++n) e += factorExponent(lobes_[j][n], psi_[n][p]);
      G_(p, j) = productValue(e);
    }
  }

  // Bounded least squares for all mu, kept where it lowers E_err.
  void resolveMu() {
    const model::CoefficientSystem system = model::coefficientSystem(G_, w_, target_);
    // The ridge (1e-10 of the mean diagonal, as in greedyInitialGuess) only matters
    // when two lobes coincide.
    const Eigen::MatrixXd mu =
        model::solveCoefficients(system.A, system.B, 1e-10, s_.muLower(in_.bMax), in_.bMax);
    const double e = errorOf(mu);
    if (e < error_) mu_ = mu, error_ = e;
  }

  double errorOf(const Eigen::MatrixXd& mu) const {
    return (w_.asDiagonal() * (target_ - G_ * mu).rowwise().squaredNorm()).sum();
  }

  const Vector3d& groupDirection(int g) const { return psi_[groupVariate_][g * nInner_]; }
  double clampLambda(double lambda) const {
    return std::clamp(lambda, s_.lambdaLower(), s_.lambdaMax);
  }

  const PaperInputs& in_;
  const FitSettings& s_;
  const ParameterLayout L_;
  const int nGroups_, nInner_, K_;
  const double flat_;       // the bandwidth of a flat factor: 0, clamped to the bounds
  Eigen::MatrixXd target_;  // K x 3, permuted group-major
  Eigen::VectorXd w_;
  std::vector<std::vector<Vector3d>> psi_;
  std::vector<int> innerVariates_;  // searched in stage 1
  int groupVariate_ = -1;           // fitted in stage 2
  std::vector<int> scoringGroups_;
  // Stage 1's scoring pairs as arrays, with scratch space for stageOneGain.
  struct Scoring {
    std::vector<Eigen::ArrayXd> x, y, z;  // [searched variate] psi components
    Eigen::ArrayXd w;
    Eigen::ArrayXXd residual;  // S x 3
    Eigen::ArrayXd e, h, wh;
  };
  mutable Scoring scoring_;

  std::vector<std::vector<Factor>> innerPart_;  // [J][innerVariates_]
  Eigen::MatrixXd innerColumns_;                // K x J: the inner parts at every pair
  std::vector<Eigen::MatrixXd> coefficients_;   // [nGroups] J x 3

  std::vector<std::vector<Factor>> lobes_;  // [J][Np]
  Eigen::MatrixXd G_;                       // K x J: the lobes at every pair
  Eigen::MatrixXd mu_;                      // J x 3
  double error_ = 0.0;
};

}  // namespace

// Section 6.1 leaves the order of the variates open and suggests brute force for a
// few: both orders are run and the one of lower E_err is kept.
void paperInitialGuess(const Btf& btf, int texel, const FitSettings& settings,
                       const std::vector<double>& alphas, double bMax, double* x) {
  const PaperInputs inputs(btf, texel, settings, alphas, bMax);
  const VariateAtATime byView(inputs, true);
  const VariateAtATime byLight(inputs, false);
  (byLight.error() < byView.error() ? byLight : byView).write(x);
}

}  // namespace lobe
