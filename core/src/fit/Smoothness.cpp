#include "lobe/fit/Smoothness.h"

#include <cmath>
#include <string>

#include "lobe/model/ModelConstants.h"
#include "lobe/util/Error.h"

namespace lobe {

namespace {

// Term indices, in the order of Eq. (15) and SmoothnessWeights::beta.
enum Term { kMu = 0, kXi = 1, kLambda = 2, kLx = 3, kAlpha = 4 };

// The unit centre the model sees (ParameterLayout.h: centres are normalised
// inside the model); returns 1/|v|, the factor of d(v/|v|)/dv = (I - u u^T)/|v|.
// Below the model's own floor the direction is meaningless, so it is taken as
// +z with 1/|v| = 0: such a centre of t gets no gradient (it has no direction
// to move along), and such a neighbour's centre reads as +z.
inline double unitCentre(const double* v, double u[3]) {
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(norm > model::kCentreNormMin)) {
    u[0] = 0.0, u[1] = 0.0, u[2] = 1.0;
    return 0.0;
  }
  const double inv = 1.0 / norm;
  u[0] = v[0] * inv, u[1] = v[1] * inv, u[2] = v[2] * inv;
  return inv;
}

// Squared differences of one contiguous block against the neighbours, the
// common form of Eq. (16), (18) and (20) (here for mu and alpha). Adds
// beta dE/dx into g when g is set.
double blockDifference(const double* x, const std::vector<const double*>& nb, int begin, int end,
                       double beta, double* g) {
  double E = 0.0;
  for (int i = begin; i < end; ++i) {
    double sumD = 0.0;
    for (const double* p : nb) {
      const double d = x[i] - p[i];
      E += d * d;
      sumD += d;
    }
    if (g) g[i] += 2.0 * beta * sumD;
  }
  return E;
}

// The unweighted terms of Eq. (16)-(20) for the terms in `need`; adds
// sum_k beta_k dE_k/dx into g for the blocks in `blocks` (g may be null).
// One pass per parameter over the neighbours: no scratch storage, so the
// per-evaluation cost is plain arithmetic (about 9 x 102 numbers for J = 8).
std::array<double, 5> smoothnessTerms(const ParameterLayout& L, const double* x,
                                      const std::vector<const double*>& nb,
                                      const std::array<double, 5>& beta,
                                      const std::array<bool, 5>& need, double* g,
                                      BlockMask blocks) {
  std::array<double, 5> E{};
  const int J = L.J, Np = L.Np;

  if (need[kMu])  // Eq. (16)
    E[kMu] = blockDifference(x, nb, L.muOffset(), L.muOffset() + L.blockSize(Block::Mu), beta[kMu],
                             g && blocks.has(Block::Mu) ? g : nullptr);

  if (need[kXi] || need[kLambda] || need[kLx]) {
    const bool centres = need[kXi] || need[kLx];
    double* gXi = g && blocks.has(Block::Xi) ? g : nullptr;
    double* gLambda = g && blocks.has(Block::Lambda) ? g : nullptr;
    for (int j = 0; j < J; ++j)
      for (int n = 0; n < Np; ++n) {
        const int iXi = L.xi(j, n), iLambda = L.lambda(j, n);
        double u[3];
        const double invNorm = unitCentre(x + iXi, u);
        const double lambda = x[iLambda];
        double dEdu[3] = {0.0, 0.0, 0.0}, dEdLambda = 0.0;
        for (const double* p : nb) {
          double v[3] = {0.0, 0.0, 1.0};  // the neighbour's unit centre xi_jn(t')
          if (centres) unitCentre(p + iXi, v);
          const double lambdaN = p[iLambda];
          if (need[kXi]) {  // Eq. (17): d/du (1 - u . v) = -v
            E[kXi] += 1.0 - (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]);
            for (int a = 0; a < 3; ++a) dEdu[a] -= beta[kXi] * v[a];
          }
          if (need[kLambda]) {  // Eq. (18)
            const double d = lambda - lambdaN;
            E[kLambda] += d * d;
            dEdLambda += 2.0 * beta[kLambda] * d;
          }
          if (need[kLx]) {  // Eq. (19): r = lambda u - lambda' v
            double r[3], r2 = 0.0, ru = 0.0;
            for (int a = 0; a < 3; ++a) {
              r[a] = lambda * u[a] - lambdaN * v[a];
              r2 += r[a] * r[a];
              ru += r[a] * u[a];
            }
            E[kLx] += r2;
            dEdLambda += 2.0 * beta[kLx] * ru;
            for (int a = 0; a < 3; ++a) dEdu[a] += 2.0 * beta[kLx] * lambda * r[a];
          }
        }
        if (gXi && centres) {  // chain rule through u = xi / |xi|
          const double ug = u[0] * dEdu[0] + u[1] * dEdu[1] + u[2] * dEdu[2];
          for (int a = 0; a < 3; ++a) gXi[iXi + a] += invNorm * (dEdu[a] - ug * u[a]);
        }
        if (gLambda) gLambda[iLambda] += dEdLambda;
      }
  }

  if (need[kAlpha])  // Eq. (20)
    E[kAlpha] = blockDifference(x, nb, L.alphaOffset(), L.alphaOffset() + L.blockSize(Block::Alpha),
                                beta[kAlpha], g && blocks.has(Block::Alpha) ? g : nullptr);
  return E;
}

}  // namespace

SmoothnessPrior::SmoothnessPrior(SmoothnessWeights weights,
                                 std::vector<std::vector<const double*>> neighbours,
                                 std::vector<double> norm2, double weightSum)
    : weights_(weights),
      neighbours_(std::move(neighbours)),
      norm2_(std::move(norm2)),
      weightSum_(weightSum) {
  static constexpr const char* kNames[5] = {"mu", "xi", "lambda", "lambda-xi", "alpha"};
  for (int k = 0; k < 5; ++k)
    if (!(weights_.beta[k] >= 0.0 && std::isfinite(weights_.beta[k])))
      throw InputError(std::string("--smooth: the ") + kNames[k] +
                       " weight must be finite and >= 0, got " + std::to_string(weights_.beta[k]));
  if (!(weightSum_ >= 0.0 && std::isfinite(weightSum_)))
    throw InputError("smoothness: the sum of the pair weights must be finite and >= 0");
  for (double n2 : norm2_)
    if (!(n2 >= 0.0 && std::isfinite(n2)))
      throw InputError("smoothness: a texel's ||rho||^2 must be finite and >= 0");
}

// Eq. (15), with the effective weights of the header: b_mu W for E_mu, whose
// units are those of rho^2 per pair, and b ||rho_t||^2_w for the dimensionless
// terms, so that the betas are relative to the texel's E_err.
double SmoothnessPrior::evaluate(const ParameterLayout& layout, int texel, const double* x,
                                 double* g, BlockMask blocks) const {
  if (texel < 0 || std::size_t(texel) >= neighbours_.size()) return 0.0;
  const std::vector<const double*>& nb = neighbours_[std::size_t(texel)];
  if (nb.empty()) return 0.0;
  const std::array<double, 5> beta = effectiveBetas(texel);
  std::array<bool, 5> need;
  for (int k = 0; k < 5; ++k) need[k] = beta[k] != 0.0;  // a zero weight costs nothing
  const std::array<double, 5> E = smoothnessTerms(layout, x, nb, beta, need, g, blocks);
  double Eaddl = 0.0;
  for (int k = 0; k < 5; ++k) Eaddl += beta[k] * E[k];
  return Eaddl;
}

std::array<double, 5> SmoothnessPrior::effectiveBetas(int texel) const {
  const double norm2 = std::size_t(texel) < norm2_.size() ? norm2_[std::size_t(texel)] : 0.0;
  std::array<double, 5> beta;
  for (int k = 0; k < 5; ++k) beta[k] = weights_.beta[k] * (k == kMu ? weightSum_ : norm2);
  return beta;
}

// The second derivatives of Eq. (15)-(20) along each parameter. E_mu, E_lambda
// and E_alpha are sums of squares (2 per neighbour); in E_lx = |lambda u -
// lambda' v|^2, |u| = 1 gives 2 along lambda and -2 lambda lambda' u'' . v
// along a centre component; E_xi = 1 - u . v gives -u'' . v.
void SmoothnessPrior::addHessianDiagonal(const ParameterLayout& L, int texel, const double* x,
                                         double* hdiag) const {
  if (texel < 0 || std::size_t(texel) >= neighbours_.size()) return;
  const std::vector<const double*>& nb = neighbours_[std::size_t(texel)];
  if (nb.empty()) return;
  const std::array<double, 5> beta = effectiveBetas(texel);
  const double count = double(nb.size());
  for (int i = L.muOffset(); i < L.muOffset() + L.blockSize(Block::Mu); ++i)
    hdiag[i] += 2.0 * beta[kMu] * count;  // Eq. (16)
  for (int i = L.alphaOffset(); i < L.alphaOffset() + L.blockSize(Block::Alpha); ++i)
    hdiag[i] += 2.0 * beta[kAlpha] * count;  // Eq. (20)
  const bool centres = beta[kXi] != 0.0 || beta[kLx] != 0.0;
  for (int j = 0; j < L.J; ++j)
    for (int n = 0; n < L.Np; ++n) {
      const int iXi = L.xi(j, n), iLambda = L.lambda(j, n);
      hdiag[iLambda] += 2.0 * (beta[kLambda] + beta[kLx]) * count;  // Eq. (18), (19)
      double u[3];
      const double invNorm = unitCentre(x + iXi, u);
      if (!centres || invNorm == 0.0) continue;  // no direction, no gradient (see unitCentre)
      const double lambda = x[iLambda];
      for (const double* p : nb) {
        double v[3];
        unitCentre(p + iXi, v);
        const double uv = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        // Eq. (17) and (19): both are c (1 - u . v) plus terms constant in the centre.
        const double c = beta[kXi] + 2.0 * beta[kLx] * lambda * p[iLambda];
        for (int a = 0; a < 3; ++a)
          hdiag[iXi + a] -=
              c * ((3.0 * u[a] * u[a] - 1.0) * uv - 2.0 * u[a] * v[a]) * invNorm * invNorm;
      }
    }
}

// Eq. (16) in the fitter's convention sum_c mu_c^T A mu_c - 2 B_c . mu_c:
// b sum_t' ||mu_j - mu_j(t')||^2 = b n mu_j^2 - 2 b (sum_t' mu_j(t')) mu_j + const.
void SmoothnessPrior::addMuSystem(const ParameterLayout& layout, int texel, double* A,
                                  double* B) const {
  if (texel < 0 || std::size_t(texel) >= neighbours_.size()) return;
  const std::vector<const double*>& nb = neighbours_[std::size_t(texel)];
  const double beta = weights_.beta[kMu] * weightSum_;
  if (nb.empty() || beta == 0.0) return;
  const int J = layout.J;
  const double n = double(nb.size());
  for (int j = 0; j < J; ++j) {
    A[j * J + j] += beta * n;
    for (int c = 0; c < 3; ++c) {
      double sumMu = 0.0;
      for (const double* p : nb) sumMu += p[layout.mu(j, c)];
      B[j * 3 + c] += beta * sumMu;
    }
  }
}

std::array<double, 5> SmoothnessPrior::terms(const ParameterLayout& layout, int texel,
                                             const double* x) const {
  if (texel < 0 || std::size_t(texel) >= neighbours_.size()) return {};
  const std::vector<const double*>& nb = neighbours_[std::size_t(texel)];
  if (nb.empty()) return {};
  const std::array<double, 5> ones{1.0, 1.0, 1.0, 1.0, 1.0};
  const std::array<bool, 5> all{true, true, true, true, true};
  return smoothnessTerms(layout, x, nb, ones, all, nullptr, BlockMask{});
}

}  // namespace lobe
