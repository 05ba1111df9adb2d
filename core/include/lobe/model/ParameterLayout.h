#pragma once
// The per-texel parameter vector of Eq. (8)/(11): the order in which the solver,
// the backends and the project file see one texel's parameters.
//
//   mu[J][3] | xi[J][Np][3] | lambda[J][Np] | alpha[Np][2]
//
// Centres xi are stored as unnormalised 3-vectors and normalised inside the
// model (docs/MODEL.md, "Numerical care": no pole singularity). Stored to disk or
// counted for compression they are 2 numbers each (docs/MODEL.md: 102 for J=8, Np=3).

#include <cassert>
#include <cstdint>

namespace lobe {

enum class Block : std::uint8_t { Mu = 0, Xi = 1, Lambda = 2, Alpha = 3 };

// A set of blocks, e.g. the ones whose gradient a backend must fill.
struct BlockMask {
  std::uint8_t bits = 0;
  static constexpr BlockMask all() { return {0xF}; }
  static constexpr BlockMask of(Block b) { return {std::uint8_t(1u << unsigned(b))}; }
  constexpr bool has(Block b) const { return bits & (1u << unsigned(b)); }
  constexpr BlockMask operator|(BlockMask o) const { return {std::uint8_t(bits | o.bits)}; }
  constexpr bool operator==(const BlockMask&) const = default;
};

struct ParameterLayout {
  int J = 8;   // lobes
  int Np = 3;  // variates

  constexpr int muOffset() const { return 0; }
  constexpr int xiOffset() const { return 3 * J; }
  constexpr int lambdaOffset() const { return xiOffset() + 3 * J * Np; }
  constexpr int alphaOffset() const { return lambdaOffset() + J * Np; }
  constexpr int size() const { return alphaOffset() + 2 * Np; }

  constexpr int mu(int j, int c) const { return muOffset() + 3 * j + c; }
  constexpr int xi(int j, int n) const { return xiOffset() + 3 * (j * Np + n); }
  constexpr int lambda(int j, int n) const { return lambdaOffset() + j * Np + n; }
  constexpr int alpha(int n, int i) const { return alphaOffset() + 2 * n + i; }

  constexpr int offset(Block b) const {
    switch (b) {
      case Block::Mu:
        return muOffset();
      case Block::Xi:
        return xiOffset();
      case Block::Lambda:
        return lambdaOffset();
      case Block::Alpha:
        return alphaOffset();
    }
    return 0;
  }
  constexpr int blockSize(Block b) const {
    switch (b) {
      case Block::Mu:
        return 3 * J;
      case Block::Xi:
        return 3 * J * Np;
      case Block::Lambda:
        return J * Np;
      case Block::Alpha:
        return 2 * Np;
    }
    return 0;
  }
  // Numbers per texel when stored (centres as 2 numbers): 3J + 2JNp + JNp + 2Np.
  constexpr int storedCount() const { return 3 * J + 2 * J * Np + J * Np + 2 * Np; }
};

}  // namespace lobe
