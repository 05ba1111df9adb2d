// InitialGuessMethod::Greedy and incremental J: the matching pursuit described in
// lobe/fit/InitialGuess.h.

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "InitialGuessStrategies.h"
#include "lobe/fit/InitialGuess.h"
#include "lobe/model/CoefficientSolve.h"
#include "lobe/model/LobeProduct.h"
#include "lobe/model/SrbfReference.h"

namespace lobe {
namespace {

using Eigen::Vector3d;

// Variates searched over the bandwidth grid; later ones start flat (lambda 0).
constexpr int kSearchedVariates = 3;

struct Lobe {
  std::vector<Vector3d> centre;
  std::vector<double> lambda;
};

// The psi directions of one texel's pairs under fixed alphas, and the search
// for the candidate lobe that removes most energy from a residual.
class GreedySearch {
 public:
  GreedySearch(const Btf& btf, int Np, const double* alphas, const FitSettings& settings)
      : Np_(Np), K_(btf.pairCount()), settings_(settings), psi_(Np, std::vector<Vector3d>(K_)) {
    const Sampling& S = btf.sampling();
    for (int n = 0; n < Np; ++n)
      for (int k = 0; k < K_; ++k)
        psi_[n][k] = model::psi(alphas[2 * n], alphas[2 * n + 1], S.light(k).w, S.view(k).w);
    const int stride = std::max(1, K_ / kScoringPairs);
    for (int k = 0; k < K_; k += stride) scoring_.push_back(k);
  }

  double value(const Lobe& lobe, int k) const {
    double e = 0.0;
    for (int n = 0; n < Np_; ++n)
      e += model::variateExponent(lobe.lambda[n], psi_[n][k], lobe.centre[n]);
    return model::productValue(e);  // Eq. (4)
  }

  // residual: K x 3.
  Lobe best(const Eigen::MatrixXd& residual) const {
    std::vector<int> order(scoring_.size());
    std::iota(order.begin(), order.end(), 0);
    const int peaks = std::min<int>(kPeakCandidates, int(order.size()));
    std::partial_sort(order.begin(), order.begin() + peaks, order.end(), [&](int a, int b) {
      return residual.row(scoring_[a]).squaredNorm() > residual.row(scoring_[b]).squaredNorm();
    });
    std::vector<std::vector<Vector3d>> centres;
    centres.push_back(std::vector<Vector3d>(Np_, Vector3d::UnitZ()));
    for (int p = 0; p < peaks; ++p) {
      std::vector<Vector3d> c(Np_);
      for (int n = 0; n < Np_; ++n) {
        Vector3d d = psi_[n][scoring_[order[p]]];
        // Editable: the centre goes onto the upper hemisphere of its variate.
        if (settings_.editable) d.z() = std::max(d.z(), 0.0);
        c[n] = safeNormalised(d);
      }
      centres.push_back(c);
    }
    const int searched = std::min(Np_, kSearchedVariates);
    int combos = 1;
    for (int n = 0; n < searched; ++n) combos *= int(kBandwidthGrid.size());

    // Unsearched and fallback bandwidths are clamped too, so the guess stays within
    // section 7.2's bounds when they exclude 0 or 1 (a no-op for the defaults).
    const double flat = std::clamp(0.0, settings_.lambdaLower(), settings_.lambdaMax);
    Lobe best{
        std::vector<Vector3d>(Np_, Vector3d::UnitZ()),
        std::vector<double>(Np_, std::clamp(1.0, settings_.lambdaLower(), settings_.lambdaMax))};
    double bestGain = 0.0;
    std::vector<std::vector<double>> dots(searched, std::vector<double>(scoring_.size()));
    for (const auto& c : centres) {
      for (int n = 0; n < searched; ++n)
        for (std::size_t s = 0; s < scoring_.size(); ++s)
          dots[n][s] = model::cosineMinusOne(psi_[n][scoring_[s]], c[n]);
      for (int combo = 0; combo < combos; ++combo) {
        std::vector<double> lambda(Np_, flat);
        for (int n = 0, code = combo; n < searched; ++n, code /= int(kBandwidthGrid.size()))
          lambda[n] = std::clamp(kBandwidthGrid[code % kBandwidthGrid.size()],
                                 settings_.lambdaLower(), settings_.lambdaMax);
        double gg = 0.0;
        Vector3d gr = Vector3d::Zero();
        for (std::size_t s = 0; s < scoring_.size(); ++s) {
          double e = 0.0;
          for (int n = 0; n < searched; ++n) e += lambda[n] * dots[n][s];
          const double g = model::productValue(e);  // Eq. (4)
          gg += g * g;
          gr += g * residual.row(scoring_[s]).transpose();
        }
        // Energy that a least-squares multiple of this lobe removes from the residual
        // (editable: a non-negative multiple, so only the channels it can raise).
        if (settings_.editable) gr = gr.cwiseMax(0.0);
        const double gain = gg > 0.0 ? gr.squaredNorm() / gg : 0.0;
        if (gain > bestGain * (1.0 + 1e-12)) {
          bestGain = gain;
          best = Lobe{c, lambda};
        }
      }
    }
    return best;
  }

  int K() const { return K_; }

 private:
  int Np_, K_;
  const FitSettings& settings_;
  std::vector<std::vector<Vector3d>> psi_;
  std::vector<int> scoring_;
};

void writeLobe(const ParameterLayout& L, int j, const Lobe& lobe, const double mu[3], double* x) {
  for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = std::isfinite(mu[c]) ? mu[c] : 0.0;
  for (int n = 0; n < L.Np; ++n) {
    for (int a = 0; a < 3; ++a) x[L.xi(j, n) + a] = lobe.centre[n][a];
    x[L.lambda(j, n)] = lobe.lambda[n];
  }
}

}  // namespace

// The greedy matching pursuit described in InitialGuess.h (InitialGuessMethod::Greedy).
void greedyInitialGuess(const Btf& btf, int texel, const FitSettings& settings,
                        const std::vector<double>& alphas, double bMax, double* x) {
  const ParameterLayout L = settings.layout();
  const GreedySearch search(btf, L.Np, alphas.data(), settings);
  const int K = search.K();
  const Eigen::MatrixXd target = targetOf(btf, texel);
  Eigen::MatrixXd residual = target, G(K, 0), mu(0, 3);
  std::vector<Lobe> lobes;
  for (int j = 0; j < L.J; ++j) {
    lobes.push_back(search.best(residual));
    G.conservativeResize(K, j + 1);
    for (int k = 0; k < K; ++k) G(k, j) = search.value(lobes.back(), k);
    // All coefficients by ridge-regularised least squares; the ridge (1e-10 of the
    // mean diagonal) only matters when two lobes coincide.
    const model::CoefficientSystem system = model::coefficientSystem(G, Eigen::VectorXd(), target);
    mu = model::solveCoefficients(system.A, system.B, 1e-10, settings.muLower(bMax), bMax);
    residual = target - G * mu;
  }
  for (int j = 0; j < L.J; ++j) {
    const double m[3] = {mu(j, 0), mu(j, 1), mu(j, 2)};
    writeLobe(L, j, lobes[j], m, x);
  }
  for (int i = 0; i < 2 * L.Np; ++i) x[L.alphaOffset() + i] = alphas[i];
}

void appendGreedyLobe(const Btf& btf, int texel, const ParameterLayout& from, const double* x,
                      const FitSettings& settings, double bMax, double* out) {
  const ParameterLayout to{from.J + 1, from.Np};
  const GreedySearch search(btf, from.Np, x + from.alphaOffset(), settings);
  const Sampling& S = btf.sampling();
  Eigen::MatrixXd residual = targetOf(btf, texel);
  for (int k = 0; k < search.K(); ++k)
    residual.row(k) -= model::evaluate(from, x, S.light(k).w, S.view(k).w).transpose();
  const Lobe lobe = search.best(residual);
  // The new lobe's coefficient: the least-squares multiple against the residual.
  double gg = 0.0;
  Vector3d gr = Vector3d::Zero();
  for (int k = 0; k < search.K(); ++k) {
    const double g = search.value(lobe, k);
    gg += g * g;
    gr += g * residual.row(k).transpose();
  }
  double mu[3];
  for (int c = 0; c < 3; ++c)
    mu[c] = gg > 0.0 ? std::clamp(gr[c] / gg, settings.muLower(bMax), bMax) : 0.0;
  for (int j = 0; j < from.J; ++j) {
    for (int c = 0; c < 3; ++c) out[to.mu(j, c)] = x[from.mu(j, c)];
    for (int n = 0; n < from.Np; ++n) {
      for (int a = 0; a < 3; ++a) out[to.xi(j, n) + a] = x[from.xi(j, n) + a];
      out[to.lambda(j, n)] = x[from.lambda(j, n)];
    }
  }
  writeLobe(to, from.J, lobe, mu, out);
  for (int i = 0; i < 2 * from.Np; ++i) out[to.alphaOffset() + i] = x[from.alphaOffset() + i];
}

}  // namespace lobe
