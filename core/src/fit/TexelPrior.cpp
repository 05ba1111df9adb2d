#include "lobe/fit/TexelPrior.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace lobe {

void TexelPrior::addHessianDiagonal(const ParameterLayout& L, int texel, const double* x,
                                    double* hdiag) const {
  const int n = L.size();
  const std::size_t size = static_cast<std::size_t>(n);
  std::vector<double> xp(x, x + n), plus(size), minus(size);
  for (int i = 0; i < n; ++i) {
    // A step of 1e-5 relative: the gradient is smooth, and its difference stays
    // far above rounding (about 1e-11 of its size).
    const double h = 1e-5 * std::max(1.0, std::abs(x[i]));
    std::fill(plus.begin(), plus.end(), 0.0);
    std::fill(minus.begin(), minus.end(), 0.0);
    xp[i] = x[i] + h;
    evaluate(L, texel, xp.data(), plus.data(), BlockMask::all());
    xp[i] = x[i] - h;
    evaluate(L, texel, xp.data(), minus.data(), BlockMask::all());
    xp[i] = x[i];
    hdiag[i] += (plus[i] - minus[i]) / (2.0 * h);
  }
}

}  // namespace lobe
