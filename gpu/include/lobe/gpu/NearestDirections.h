#pragma once
// Interpolation between measured directions for raw-data rendering: a direction
// w is blended from its 3 nearest measured directions d_1..d_3 (chord distances
// r_1 <= r_2 <= r_3, and r_4 to the 4th nearest) with weights
//
//   w_i ~ (r_4 - r_i) / (r_i + eps),   normalised to sum 1.
//
// Inverse distance makes a measured direction come back exactly (its weight
// dominates as r_1 -> 0), and the factor r_4 - r_i takes the 3rd weight to zero
// where the 3rd and 4th nearest swap, so the blend is continuous in w.
//
// The shader (render/raw_btf.glsl) does not search every direction per pixel: a
// grid over the hemisphere (polar map p = theta / 90deg (cos phi, sin phi)) lists,
// per cell, every direction that can be among the 4 nearest of any w in the cell
// (triangle inequality, see candidates()), so its search over a few candidates
// finds exactly the nearest 4 that blend() finds by brute force.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace lobe::gpu {

class NearestDirections {
 public:
  static constexpr int kBlend = 3;
  // Empty candidate slots hold this index.
  static constexpr std::uint16_t kNone = 0xFFFF;
  // Chord distance that keeps 1 / r finite at a measured direction: far below
  // float's resolution of a unit vector's distance to itself (about 1e-7) it would
  // be 0; at 1e-6 the measured direction's weight exceeds the others' by a factor
  // of r_4 / 1e-6 ~ 1e5, well inside half precision (2^-11).
  static constexpr float kEpsilon = 1e-6f;

  // `directions`: measured unit vectors, upper hemisphere. At most 65535.
  explicit NearestDirections(std::vector<Eigen::Vector3f> directions);

  struct Blend {
    std::array<int, kBlend> index{};
    std::array<float, kBlend> weight{};
  };
  // The blend of w (unit vector, z >= 0), by brute force: the CPU twin of the shader.
  Blend blend(const Eigen::Vector3f& w) const;

  int size() const { return int(directions_.size()); }
  const std::vector<Eigen::Vector3f>& directions() const { return directions_; }
  // The candidate grid: gridSize x gridSize cells, candidateCount() indices per cell
  // (a multiple of 4, kNone-padded), cell (x, y) at (y gridSize + x) candidateCount().
  int gridSize() const { return grid_; }
  int candidateCount() const { return candidates_; }
  const std::vector<std::uint16_t>& candidates() const { return table_; }
  // The cell of w, as the shader computes it.
  std::array<int, 2> cellOf(const Eigen::Vector3f& w) const;

 private:
  std::vector<Eigen::Vector3f> directions_;
  int grid_ = 0, candidates_ = 0;
  std::vector<std::uint16_t> table_;
};

}  // namespace lobe::gpu
