#pragma once
// The factor search of the paper's initial guess (PaperInitialGuess.cpp,
// section 6.1), private to core/src/fit: SRBF factors, their scoring by a
// gain functor over a candidate grid, a compass-search refinement, and the
// coefficient fits of the two stages.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "lobe/fit/FitSettings.h"
#include "lobe/model/CoefficientSolve.h"
#include "lobe/model/LobeProduct.h"

namespace lobe::paper {

using Eigen::Vector3d;

// Compass search: the first centre step (0.16 rad, about 9 degrees, over half
// the 15-degree theta spacing of UBO2003) and root-bandwidth step (u = sqrt(lambda), in which
// the Gaussian's width is about linear), halved over kRefineLevels levels to
// 0.005 rad (0.3 degrees); at most kRefineSweeps accepted sweeps per level.
constexpr double kCentreStep = 0.16;
constexpr double kRootLambdaStep = 0.8;
constexpr int kRefineLevels = 6;
constexpr int kRefineSweeps = 4;
// Grid candidates refined per term and pattern of flat factors (see searchFactors).
constexpr int kRefineStarts = 2;
// A move must raise the explained energy by this fraction: it stops the search on
// rounding-level gains.
constexpr double kMinImprovement = 1e-9;
// One variate's factor G(psi . xi | lambda) of a lobe, Eq. (1).
struct Factor {
  Vector3d xi = Vector3d::UnitZ();
  double lambda = 0.0;
};

inline double factorExponent(const Factor& f, const Vector3d& psi) {
  return model::variateExponent(f.lambda, psi, f.xi);
}

using model::productValue;  // Eq. (4), capped (negative bandwidths)

// A unit vector orthogonal to the unit vector xi.
inline Vector3d tangentOf(const Vector3d& xi) {
  const Vector3d a = std::abs(xi.z()) < 0.9 ? Vector3d::UnitZ() : Vector3d::UnitX();
  return xi.cross(a).normalized();
}

// Derivative-free local maximisation of gain(factors) by compass search: each
// factor's centre is rotated by +-step along two tangent directions and its
// bandwidth moved by +-step in u = sqrt(lambda); improving moves are kept, and
// the steps halve when a sweep finds none. Flat factors (lambda == flat) are left
// alone: searchFactors explores each pattern of flat factors separately.
// Deterministic and bounded (kRefineLevels * kRefineSweeps sweeps at most).
template <class Gain>
void compassRefine(std::vector<Factor>& f, double& best, double flat, const FitSettings& s,
                   const Gain& gain) {
  const double uMax = std::sqrt(std::max(s.lambdaMax, 0.0));
  double angle = kCentreStep, du = kRootLambdaStep;
  std::vector<Factor> trial = f;
  for (int level = 0; level < kRefineLevels; ++level, angle *= 0.5, du *= 0.5) {
    for (int sweep = 0; sweep < kRefineSweeps; ++sweep) {
      bool improved = false;
      auto attempt = [&](std::size_t i, const Factor& moved) {
        trial[i] = moved;
        const double g = gain(trial);
        if (g > best * (1.0 + kMinImprovement)) {
          best = g;
          f[i] = moved;
          improved = true;
        } else {
          trial[i] = f[i];
        }
      };
      for (std::size_t i = 0; i < f.size(); ++i) {
        if (f[i].lambda == flat) continue;  // the pattern of flat factors stays fixed
        const Vector3d t1 = tangentOf(f[i].xi), t2 = f[i].xi.cross(t1);
        for (const Vector3d& t : {t1, Vector3d(-t1), t2, Vector3d(-t2)}) {
          Factor moved = f[i];
          moved.xi = (std::cos(angle) * f[i].xi + std::sin(angle) * t).normalized();
          attempt(i, moved);
        }
        const double u = std::sqrt(std::max(f[i].lambda, 0.0));
        for (double sign : {1.0, -1.0}) {
          Factor moved = f[i];
          const double v = std::clamp(u + sign * du, 0.0, uMax);
          moved.lambda = std::clamp(v * v, s.lambdaLower(), s.lambdaMax);
          if (moved.lambda != f[i].lambda) attempt(i, moved);
        }
      }
      if (!improved) break;
    }
  }
}

// Ridge-regularised weighted least squares (the ridge as in greedyInitialGuess):
// argmin_C sum_k w_k ||T_k - G_k C||^2; non-finite solutions become 0.
inline Eigen::MatrixXd weightedLeastSquares(const Eigen::Ref<const Eigen::MatrixXd>& G,
                                            const Eigen::Ref<const Eigen::VectorXd>& w,
                                            const Eigen::Ref<const Eigen::MatrixXd>& T) {
  const model::CoefficientSystem system = model::coefficientSystem(G, w, T);
  return model::solveCoefficients(system.A, system.B, 1e-10);
}

// Indices of the largest `count` scores, largest first (ties by index: deterministic).
inline std::vector<int> largest(const std::vector<double>& score, int count) {
  std::vector<int> order(score.size());
  std::iota(order.begin(), order.end(), 0);
  count = std::min<int>(count, int(order.size()));
  std::partial_sort(order.begin(), order.begin() + count, order.end(), [&](int a, int b) {
    return score[a] > score[b] || (score[a] == score[b] && a < b);
  });
  order.resize(count);
  return order;
}

// The best of `candidates` by gain after refinement. Candidates are grouped by
// which factors are flat (lambda at `flat`), and the kRefineStarts best of each
// group by grid gain are refined: a single start falls into local maxima where
// one factor compensates for another's misplaced centre, which the axis moves
// of the compass search cannot leave. When nothing has gain (a black texel) the
// fallback is returned.
template <class Gain>
std::vector<Factor> searchFactors(const std::vector<std::vector<Factor>>& candidates, double flat,
                                  std::vector<Factor> fallback, const FitSettings& s,
                                  const Gain& gain) {
  std::vector<double> score(candidates.size());
  std::vector<unsigned> pattern(candidates.size(), 0u);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    score[c] = gain(candidates[c]);
    for (std::size_t i = 0; i < candidates[c].size(); ++i)
      if (candidates[c][i].lambda == flat) pattern[c] |= 1u << i;
  }
  std::vector<unsigned> patterns = pattern;
  std::sort(patterns.begin(), patterns.end());
  patterns.erase(std::unique(patterns.begin(), patterns.end()), patterns.end());
  double bestGain = 0.0;
  for (unsigned p : patterns) {
    std::vector<double> inPattern(score);
    for (std::size_t c = 0; c < candidates.size(); ++c)
      if (pattern[c] != p) inPattern[c] = -1.0;
    for (int c : largest(inPattern, kRefineStarts)) {
      if (!(inPattern[c] > 0.0)) break;
      std::vector<Factor> f = candidates[c];
      double g = score[c];
      compassRefine(f, g, flat, s, gain);
      if (g > bestGain * (1.0 + kMinImprovement)) {
        bestGain = g;
        fallback = f;
      }
    }
  }
  return fallback;
}

}  // namespace lobe::paper
