#pragma once
// Helpers shared by the PCA and Tucker baseline tests: a small sampling of
// distinct directions and uniformly random matrices.

#include <Eigen/Core>
#include <random>
#include <vector>

#include "lobe/btf/Sampling.h"

namespace lobe::baseline {

inline lobe::Sampling makeSampling(int lights, int views) {
  std::vector<lobe::Direction> l, v;
  for (int i = 0; i < lights; ++i) l.push_back(lobe::Direction::fromDegrees(5.0 * i, 20.0 * i));
  for (int i = 0; i < views; ++i) v.push_back(lobe::Direction::fromDegrees(7.0 * i, 35.0 * i));
  return lobe::Sampling(std::move(l), std::move(v));
}

inline Eigen::MatrixXd randomMatrix(int rows, int cols, std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = u(rng);
  return m;
}

}  // namespace lobe::baseline
