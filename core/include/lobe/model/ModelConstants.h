#pragma once
// Numerical guards of the SRBF model, shared by the double reference, the
// float CPU kernel and (through shaders) the GL backend.

#include <string>
#include <utility>
#include <vector>

namespace lobe::model {

// Eq. (12) guard: psi = u / sqrt(|u|^2 + kPsiEpsilon^2) with u = alpha_1 l + alpha_2 v.
// It is smooth everywhere, equals the normalised direction to within a relative
// 5e-5 once |u| > 0.1 (kPsiEpsilon^2 / (2 |u|^2)), and goes continuously to
// psi = 0 (so every G factor becomes exp(-lambda)) when alpha_1 l + alpha_2 v = 0.
inline constexpr double kPsiEpsilon = 1e-3;

// The exponent sum_n lambda_n (psi_n . xi_n - 1) of Eq. (4) is capped here.
// It only exceeds 0 for negative bandwidths (section 7.2 allows [-32, 32]);
// exp(20) = 4.9e8 leaves room for mu up to 1e6, J = 32 lobes and a squared
// residual (about 2.4e29) below FLT_MAX = 3.4e38, so the float path cannot
// overflow. Above the cap the lobe value is constant and its gradient in
// xi, lambda and alpha is zero (the value stays continuous).
inline constexpr double kExponentMax = 20.0;

// Floor on |xi| when the stored 3-vector is normalised inside the model.
inline constexpr double kCentreNormMin = 1e-8;

// The guards above as the #define pairs of every shader (LOBE_PSI_EPSILON,
// LOBE_EXPONENT_MAX, LOBE_CENTRE_NORM_MIN), each value printed so that it reads
// back as the same double: the one way they reach GLSL, HLSL and Godot shaders.
std::vector<std::pair<std::string, std::string>> shaderDefines();

}  // namespace lobe::model
