#pragma once
// The batch interface through which many texel solvers advance in lockstep
// (docs/FITTING.md): a batch of (texel, x) in, (f, g) out.
// Implemented by the CPU backend here and by the GL compute backend (gpu/).

#include <span>
#include <string>

#include "lobe/model/ParameterLayout.h"

namespace lobe {

class Btf;

// One objective evaluation: E_err of Eq. (10) for texel `texel` at parameters x.
struct EvalItem {
  int texel = 0;
  const double* x = nullptr;  // layout.size() numbers
  double* f = nullptr;        // out: E_err
  double* g = nullptr;        // out: dE_err/dx; only the requested blocks are written
};

// The normal equations of the exact mu solve (section 6.2: given the other
// blocks, mu is linear least squares): A = G^T W G (J x J, row major),
// B = G^T W rho (J x 3, row major), with G_kj the lobe products of Eq. (4).
struct MuSystemItem {
  int texel = 0;
  const double* x = nullptr;
  double* A = nullptr;
  double* B = nullptr;
};

// The Gauss-Newton matrix J^T J of E_err (Eq. 10) over the free parameters of a
// batch call, from every s-th pair times s (gaussNewtonMatrix's, GaussNewtonSystem.h).
struct GaussNewtonItem {
  int texel = 0;
  const double* x = nullptr;
  double* H = nullptr;  // out: free.size()^2, column major (symmetric)
};

class GradientBackend {
 public:
  virtual ~GradientBackend() = default;
  virtual std::string name() const = 0;
  // Makes the texel data resident (the GL backend uploads it once). The layout
  // is per call, so a fit can grow J without moving the data again.
  virtual void bind(const Btf& btf) = 0;
  virtual void evaluate(const ParameterLayout& layout, std::span<const EvalItem> items,
                        BlockMask gradientBlocks) = 0;
  virtual void muSystems(const ParameterLayout& layout, std::span<const MuSystemItem> items) = 0;
  // free: sorted layout indices. False where the backend has none; the caller then
  // forms the matrices itself (gaussNewtonMatrix).
  virtual bool gaussNewtonMatrices(const ParameterLayout& /*layout*/,
                                   std::span<const GaussNewtonItem> /*items*/,
                                   std::span<const int> /*free*/, int /*stride*/) {
    return false;
  }
};

}  // namespace lobe
