#pragma once
// The Tucker decomposition of a BTF for the tensor baseline (lobe/baseline/TensorBaseline.h):
// the tensor's shape and the texel-block passes over it, the HOSVD's mode spectra, the
// projection onto mode factors, the texel step of the sequentially truncated HOSVD, HOOI
// updates and the reconstruction basis. Private to core/src/baseline; half rounding, the rank
// search and the byte accounting are in TensorBaseline.cpp.

#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "lobe/btf/Btf.h"

namespace lobe::baseline {

// Texels per GEMM block. Every pass streams the BTF in blocks, so no T x K double copy is ever
// held (UBO2003 at 256^2: 65536 x 19683 doubles would be 10 GB); a block of 32 texels is 5 MB.
constexpr int kBlock = 32;
// Partial sums are kept per chunk of texels, not per block: a fixed chunk count (from T alone)
// keeps the sums bit-identical on any thread count, and bounds the accumulators in memory.
constexpr int kMaxChunks = 16;

// The tensor's dimensions: X(view v, light l, colour c, texel t) = btf.at(t, v L + l, c).
struct Shape {
  int T = 0, V = 0, L = 0;
  int K3() const { return V * L * lobe::Btf::kChannels; }
};

Shape shapeOf(const lobe::Btf& btf);

// Sums body(t0, t1, acc) over blocks of texels, in parallel over fixed chunks, then adds the
// chunk sums in chunk order.
template <typename Acc, typename Body>
Acc sumOverTexels(int T, const Acc& zero, const Body& body) {
  const int chunks = std::clamp(T / (4 * kBlock), 1, kMaxChunks);
  std::vector<Acc> partial(std::size_t(chunks), zero);
  tbb::parallel_for(0, chunks, [&](int i) {
    const int t0 = int(std::int64_t(T) * i / chunks);
    const int t1 = int(std::int64_t(T) * (i + 1) / chunks);
    for (int b0 = t0; b0 < t1; b0 += kBlock)
      body(b0, std::min(t1, b0 + kBlock), partial[std::size_t(i)]);
  });
  Acc total = std::move(partial[0]);
  for (std::size_t i = 1; i < partial.size(); ++i) total += partial[i];
  return total;
}

// Runs body(t0, t1) on every block of texels, in parallel (for per-texel outputs).
template <typename Body>
void forEachBlock(int T, const Body& body) {
  tbb::parallel_for(0, (T + kBlock - 1) / kBlock, [&](int block) {
    const int t0 = block * kBlock;
    body(t0, std::min(T, t0 + kBlock));
  });
}

// Eigenpairs of a symmetric matrix (its lower triangle is read), largest first.
struct Spectrum {
  Eigen::MatrixXd vectors;
  Eigen::VectorXd values;
};

Spectrum descendingSpectrum(const Eigen::MatrixXd& gram);
Eigen::VectorXd descendingEigenvalues(const Eigen::MatrixXd& gram);

// An eigenvalue below the solver's absolute accuracy (~n eps lambda_max) is numerically zero:
// its direction is noise, and dividing by its sigma would blow it up.
double zeroEigenvalueTolerance(const Eigen::VectorXd& descending);

// The HOSVD's first step: the mode spectra of the view, light and colour unfoldings.
struct ModeSpectra {
  Spectrum view, light, colour;
  double energy = 0;  // ||X||^2, the SE ratio's denominator
};

ModeSpectra modeSpectra(const lobe::Btf& btf, const Shape& s);

// Orthonormal (until rounded) factors of the view, light and colour modes: V x Rv, L x Rl, 3 x Rc.
struct ModeFactors {
  Eigen::MatrixXd view, light, colour;
  int coreSlice() const { return int(view.cols() * light.cols() * colour.cols()); }
};

// Column t - t0 is texel t's coordinates X_t x_v F_v^T x_l F_l^T x_c F_c^T, entry
// p = (i Rl + j) Rc + cc for view, light and colour indices i, j, cc (the core slice's order).
Eigen::MatrixXd projectBlock(const lobe::Btf& btf, const Shape& s, const ModeFactors& F, int t0,
                             int t1);

// Y^T Y for the projected tensor Y (T x P): P x P, lower triangle.
Eigen::MatrixXd projectedGram(const lobe::Btf& btf, const Shape& s, const ModeFactors& F);

// The texel mode, last in the sequentially truncated HOSVD: with the other factors fixed, the
// best texel factor and core are the truncated SVD of the projection Y = U S W^T (T x P):
// U_t = Y W_r S_r^-1 and G_(t) = S_r W_r^T. When T >= P, W and S come from the P x P Gram
// Y^T Y, so the cost is one pass for the Gram and one for U_t, never a T x T matrix.
struct TexelStep {
  Eigen::MatrixXd texel;  // T x Rt, orthonormal columns (zero where sigma is numerically zero)
  Eigen::MatrixXd core;   // Rt x P, the texel-mode unfolding G_(t)
};

TexelStep texelStep(const lobe::Btf& btf, const Shape& s, const ModeFactors& F, int Rt);

enum class Mode { View, Light, Colour };

// One HOOI update (De Lathauwer et al. 2000, Alg. 4.2): with every other factor fixed and
// orthonormal, the best factor of `mode` is the leading left singular vectors of the partial
// projection Z = X x_{m != n} U_m^T, i.e. the top eigenvectors of Z_(n) Z_(n)^T.
Eigen::MatrixXd hooiFactor(const lobe::Btf& btf, const Shape& s, const ModeFactors& F,
                           const Eigen::MatrixXd& texel, Mode mode);

// B(:, r) = vec(G_r x_v U_v x_l U_l x_c U_c) in the BTF's order (v L + l) 3 + c: the basis
// ABRDF of texel rank r, so that texel t is reconstructed as B U_t(t, :)^T.
Eigen::MatrixXd basisOf(const Shape& s, const ModeFactors& F, const Eigen::MatrixXd& core);

}  // namespace lobe::baseline
