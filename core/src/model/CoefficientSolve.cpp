#include "lobe/model/CoefficientSolve.h"

#include <Eigen/Dense>
#include <algorithm>
#include <vector>

#include "lobe/optim/Lbfgsb.h"

namespace lobe::model {

CoefficientSystem coefficientSystem(const Eigen::Ref<const Eigen::MatrixXd>& G,
                                    const Eigen::Ref<const Eigen::VectorXd>& w,
                                    const Eigen::Ref<const Eigen::MatrixXd>& T) {
  if (w.size() == 0) return {G.transpose() * G, G.transpose() * T};
  const Eigen::MatrixXd WG = w.asDiagonal() * G;
  return {WG.transpose() * G, WG.transpose() * T};
}

Eigen::MatrixXd solveCoefficients(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                  const Eigen::Ref<const Eigen::MatrixXd>& B, double ridge,
                                  double bound) {
  return solveCoefficients(A, B, ridge, -bound, bound);
}

Eigen::MatrixXd solveCoefficients(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                  const Eigen::Ref<const Eigen::MatrixXd>& B, double ridge,
                                  double lower, double upper) {
  const int J = int(A.rows());
  if (J == 0) return Eigen::MatrixXd(0, B.cols());
  Eigen::MatrixXd Ar = A;
  Ar.diagonal().array() += ridge * std::max(A.trace() / J, 1e-300);
  Eigen::MatrixXd mu = Ar.ldlt().solve(B);
  if (!mu.allFinite()) mu.setZero();
  if (mu.minCoeff() >= lower && mu.maxCoeff() <= upper) return mu;
  // Outside the box: minimise 0.5 mu^T A mu - B^T mu per channel within it.
  for (int c = 0; c < int(B.cols()); ++c) {
    optim::LbfgsbOptions o;
    o.maxIterations = 200;
    o.pgtol = 1e-12;
    optim::Lbfgsb opt(J, o);
    const std::size_t n = static_cast<std::size_t>(J);
    std::vector<double> lo(n, lower), hi(n, upper), x0(n);
    for (int j = 0; j < J; ++j) x0[std::size_t(j)] = std::clamp(mu(j, c), lower, upper);
    opt.setBounds(lo.data(), hi.data());
    optim::LbfgsbState st = opt.start(x0.data());
    Eigen::VectorXd g(J);
    while (st == optim::LbfgsbState::Evaluate) {
      Eigen::Map<const Eigen::VectorXd> m(opt.x(), J);
      g = Ar * m - B.col(c);
      st = opt.answer(0.5 * m.dot(Ar * m) - B.col(c).dot(m), g.data());
    }
    for (int j = 0; j < J; ++j) mu(j, c) = opt.bestX()[j];
  }
  return mu;
}

}  // namespace lobe::model
