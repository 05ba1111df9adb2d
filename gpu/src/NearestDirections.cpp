#include "lobe/gpu/NearestDirections.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "lobe/util/Error.h"

namespace lobe::gpu {

namespace {

// Candidate lists longer than this cost more shader time than a finer grid does.
constexpr int kMaxCandidates = 16;
constexpr int kMinGrid = 16, kMaxGrid = 256;

// The direction at polar-map point p (|p| = theta / 90 degrees; beyond 1 below the
// horizon, which the corner cells reach).
Eigen::Vector3d directionAt(const Eigen::Vector2d& p) {
  const double r = p.norm();
  const double theta = r * std::numbers::pi / 2;
  if (r == 0) return Eigen::Vector3d::UnitZ();
  return {std::sin(theta) * p.x() / r, std::sin(theta) * p.y() / r, std::cos(theta)};
}

}  // namespace

NearestDirections::NearestDirections(std::vector<Eigen::Vector3f> directions)
    : directions_(std::move(directions)) {
  const int D = size();
  if (D < 1 || D >= kNone) throw InputError("raw BTF: " + std::to_string(D) + " directions");
  // The 4th nearest bounds the blend; with fewer than 4 directions every one is a
  // candidate and the grid is a single cell.
  for (grid_ = kMinGrid;; grid_ *= 2) {
    // The polar map is 1-Lipschitz into arc length scaled by pi/2 (radially equal,
    // tangentially sin(theta) <= theta), and chord <= arc: every w of a cell lies
    // within (pi/2) * half the cell's diagonal (2 / grid) of its centre's direction.
    // 1.25 covers a cell picked one off by float rounding at a cell border.
    const double reach = 1.25 * (std::numbers::pi / 2) * std::sqrt(2.0) / grid_;
    std::vector<std::vector<std::uint16_t>> cells(std::size_t(grid_) * std::size_t(grid_));
    int longest = 0;
    for (int y = 0; y < grid_; ++y)
      for (int x = 0; x < grid_; ++x) {
        const Eigen::Vector2d p(2.0 * (x + 0.5) / grid_ - 1.0, 2.0 * (y + 0.5) / grid_ - 1.0);
        const Eigen::Vector3d c = directionAt(p);
        std::vector<std::pair<double, int>> byDistance(static_cast<std::size_t>(D));
        for (int i = 0; i < D; ++i)
          byDistance[std::size_t(i)] = {(directions_[std::size_t(i)].cast<double>() - c).norm(), i};
        std::sort(byDistance.begin(), byDistance.end());
        // The 4 nearest of any w in the cell lie within r_4(c) + 2 reach of c:
        // |d - c| <= |d - w| + |w - c| <= r_4(w) + reach <= r_4(c) + 2 reach.
        const double r4 = byDistance[std::size_t(std::min(D, 4) - 1)].first;
        std::vector<std::uint16_t>& list = cells[std::size_t(y) * std::size_t(grid_) + x];
        for (const auto& [d, i] : byDistance)
          if (d <= r4 + 2 * reach || int(list.size()) < std::min(D, 4))
            list.push_back(std::uint16_t(i));
        longest = std::max(longest, int(list.size()));
      }
    if (longest > kMaxCandidates && grid_ < kMaxGrid) continue;
    candidates_ = (longest + 3) / 4 * 4;
    table_.assign(cells.size() * std::size_t(candidates_), kNone);
    for (std::size_t c = 0; c < cells.size(); ++c)
      std::copy(cells[c].begin(), cells[c].end(), table_.begin() + c * std::size_t(candidates_));
    return;
  }
}

std::array<int, 2> NearestDirections::cellOf(const Eigen::Vector3f& w) const {
  const float s = std::sqrt(w.x() * w.x() + w.y() * w.y());
  const float theta = std::atan2(s, w.z());
  const float r = theta / float(std::numbers::pi / 2);
  const float px = s > 0 ? w.x() / s * r : 0.0f, py = s > 0 ? w.y() / s * r : 0.0f;
  auto cell = [&](float p) {
    return std::clamp(int(std::floor((p * 0.5f + 0.5f) * float(grid_))), 0, grid_ - 1);
  };
  return {cell(px), cell(py)};
}

NearestDirections::Blend NearestDirections::blend(const Eigen::Vector3f& w) const {
  // The 4 nearest by chord distance |d - w| (computed as a difference, not from
  // 1 - d.w, so a measured direction gives 0 to float precision).
  std::array<float, 4> r;
  std::array<int, 4> index;
  r.fill(4.0f);  // beyond any chord: absent neighbours when fewer than 4 directions
  index.fill(0);
  for (int i = 0; i < size(); ++i) {
    const float d = (directions_[std::size_t(i)] - w).norm();
    if (d >= r[3]) continue;
    int slot = 3;
    while (slot > 0 && d < r[std::size_t(slot - 1)]) {
      r[std::size_t(slot)] = r[std::size_t(slot - 1)];
      index[std::size_t(slot)] = index[std::size_t(slot - 1)];
      --slot;
    }
    r[std::size_t(slot)] = d;
    index[std::size_t(slot)] = i;
  }
  Blend b;
  float sum = 0.0f;
  for (int i = 0; i < kBlend; ++i) {
    b.index[std::size_t(i)] = i < size() ? index[std::size_t(i)] : index[0];
    const float weight =
        i < size() ? (r[3] - r[std::size_t(i)]) / (r[std::size_t(i)] + kEpsilon) : 0.0f;
    b.weight[std::size_t(i)] = weight;
    sum += weight;
  }
  // All four equidistant (a measure-zero set): share equally.
  for (float& weight : b.weight)
    weight = sum > 0 ? weight / sum : 1.0f / float(std::min(size(), 3));
  if (sum <= 0)
    for (int i = size(); i < kBlend; ++i) b.weight[std::size_t(i)] = 0.0f;
  return b;
}

}  // namespace lobe::gpu
