#include "lobe/fit/LobeCorrespondence.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lobe {

namespace {

// lambda * xi^ for lobe j, variate n (the centre normalised as the model does).
void scaledCentre(const ParameterLayout& L, const double* x, int j, int n, double out[3]) {
  const double* xi = x + L.xi(j, n);
  const double norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
  const double s = norm > 1e-12 ? x[L.lambda(j, n)] / norm : 0.0;
  for (int a = 0; a < 3; ++a) out[a] = s * xi[a];
}

}  // namespace

std::vector<double> lobeMatchCosts(const ParameterLayout& L, const double* ref, const double* x) {
  const int J = L.J;
  double sLambda = 0.0, sMu = 0.0;
  for (int j = 0; j < J; ++j) {
    for (int n = 0; n < L.Np; ++n) sLambda += ref[L.lambda(j, n)] * ref[L.lambda(j, n)];
    for (int c = 0; c < 3; ++c) sMu += ref[L.mu(j, c)] * ref[L.mu(j, c)];
  }
  // +1: bandwidths of order 1 are broad lobes whose centres barely matter; the
  // mu floor keeps a black reference (all mu 0) from dividing by zero.
  sLambda = sLambda / J + 1.0;
  sMu = std::max(sMu / J, 1e-30);
  std::vector<double> cost(std::size_t(J) * J, 0.0);
  for (int a = 0; a < J; ++a)
    for (int b = 0; b < J; ++b) {
      double lx = 0.0, mu = 0.0;
      for (int n = 0; n < L.Np; ++n) {
        double pa[3], pb[3];
        scaledCentre(L, x, a, n, pa);
        scaledCentre(L, ref, b, n, pb);
        for (int k = 0; k < 3; ++k) lx += (pa[k] - pb[k]) * (pa[k] - pb[k]);  // Eq. (19)
      }
      for (int c = 0; c < 3; ++c) {
        const double d = x[L.mu(a, c)] - ref[L.mu(b, c)];  // Eq. (16)
        mu += d * d;
      }
      cost[std::size_t(a) * J + b] = lx / sLambda + mu / sMu;
    }
  return cost;
}

// The shortest-augmenting-path form of the Hungarian method: rows are added one
// at a time; u, v are the dual potentials, way[] the alternating path.
std::vector<int> minimumCostAssignment(const std::vector<double>& cost, int n) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(n + 1, 0.0);
  std::vector<int> rowOf(n + 1, 0), way(n + 1, 0);  // rowOf[col], 1-based, 0 = free
  for (int i = 1; i <= n; ++i) {
    rowOf[0] = i;
    int col0 = 0;
    std::vector<double> minv(n + 1, inf);
    std::vector<char> used(n + 1, 0);
    do {
      used[col0] = 1;
      const int i0 = rowOf[col0];
      double delta = inf;
      int col1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double c = cost[std::size_t(i0 - 1) * n + (j - 1)] - u[i0] - v[j];
        if (c < minv[j]) minv[j] = c, way[j] = col0;
        if (minv[j] < delta) delta = minv[j], col1 = j;
      }
      // A NaN cost row (non-finite parameters) would leave col1 at 0: take the
      // first free column so that the result stays a permutation.
      if (col1 == 0)
        for (int j = 1; j <= n && col1 == 0; ++j)
          if (!used[j]) col1 = j, delta = 0.0;
      for (int j = 0; j <= n; ++j)
        if (used[j]) {
          u[rowOf[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      col0 = col1;
    } while (rowOf[col0] != 0);
    do {
      const int col1 = way[col0];
      rowOf[col0] = rowOf[col1];
      col0 = col1;
    } while (col0 != 0);
  }
  std::vector<int> colOfRow(n, 0);
  for (int j = 1; j <= n; ++j) colOfRow[rowOf[j] - 1] = j - 1;
  return colOfRow;
}

std::vector<int> matchLobes(const ParameterLayout& L, const double* ref, const double* x) {
  const std::vector<int> colOfRow = minimumCostAssignment(lobeMatchCosts(L, ref, x), L.J);
  std::vector<int> slot(L.J);
  for (int a = 0; a < L.J; ++a) slot[colOfRow[a]] = a;
  return slot;
}

void permuteLobes(const ParameterLayout& L, const std::vector<int>& slot, double* x) {
  const std::vector<double> old(x, x + L.size());
  for (int b = 0; b < L.J; ++b) {
    const int a = slot[b];
    for (int c = 0; c < 3; ++c) x[L.mu(b, c)] = old[L.mu(a, c)];
    for (int n = 0; n < L.Np; ++n) {
      for (int k = 0; k < 3; ++k) x[L.xi(b, n) + k] = old[L.xi(a, n) + k];
      x[L.lambda(b, n)] = old[L.lambda(a, n)];
    }
  }
}

double lobeEnergy(const ParameterLayout& L, const double* x, int j) {
  double mu = 0.0, extent = 1.0;
  for (int c = 0; c < 3; ++c) mu += x[L.mu(j, c)];
  for (int n = 0; n < L.Np; ++n) {
    const double lambda = x[L.lambda(j, n)];
    // (1 - e^(-2 lambda)) / lambda, with its limit 2 at lambda = 0.
    extent *= std::abs(lambda) < 1e-8 ? 2.0 : -std::expm1(-2.0 * lambda) / lambda;
  }
  return mu * extent;
}

std::vector<int> energyOrder(const ParameterLayout& L, const std::vector<double>& params) {
  const std::size_t n = std::size_t(L.size()), texels = n > 0 ? params.size() / n : 0;
  std::vector<double> mean(std::size_t(L.J), 0.0);
  for (std::size_t t = 0; t < texels; ++t)
    for (int j = 0; j < L.J; ++j) mean[std::size_t(j)] += lobeEnergy(L, params.data() + t * n, j);
  std::vector<int> slot(std::size_t(L.J));
  for (int j = 0; j < L.J; ++j) slot[std::size_t(j)] = j;
  std::stable_sort(slot.begin(), slot.end(),
                   [&](int a, int b) { return mean[std::size_t(a)] > mean[std::size_t(b)]; });
  return slot;
}

bool alignLobes(const ParameterLayout& L, const double* ref, double* x) {
  const std::vector<int> slot = matchLobes(L, ref, x);
  bool changed = false;
  for (int b = 0; b < L.J; ++b) changed = changed || slot[b] != b;
  if (changed) permuteLobes(L, slot, x);
  return changed;
}

}  // namespace lobe
