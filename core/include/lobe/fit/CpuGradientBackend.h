#pragma once
// The CPU GradientBackend: TBB over the texels of a batch, and per texel a
// chunked sample loop in explicit SIMD blocks (float by default, double on request).

#include <memory>
#include <vector>

#include "lobe/fit/GradientBackend.h"

namespace lobe {

enum class Precision { Float, Double };

class CpuGradientBackend final : public GradientBackend {
 public:
  explicit CpuGradientBackend(Precision precision = Precision::Float);
  ~CpuGradientBackend() override;

  std::string name() const override;
  void bind(const Btf& btf) override;
  void evaluate(const ParameterLayout& layout, std::span<const EvalItem> items,
                BlockMask gradientBlocks) override;
  void muSystems(const ParameterLayout& layout, std::span<const MuSystemItem> items) override;
  // In the backend's precision from the bound data (CpuGaussNewtonKernel.h).
  bool gaussNewtonMatrices(const ParameterLayout& layout, std::span<const GaussNewtonItem> items,
                           std::span<const int> free, int stride) override;

  // Floating-point operations of one evaluation with the full gradient, from the
  // explicit count in CpuGradientBackend.cpp (used by bench/ for GFLOP/s).
  static double flopsPerEvaluation(int K, const ParameterLayout& layout);

  struct Data;
  struct Subsample;

 private:
  Precision precision_;
  std::unique_ptr<Data> data_;
  std::unique_ptr<Subsample> subsample_;  // of the Gauss-Newton matrix
};

}  // namespace lobe
