// γ(τ) of the INR (docs/MODEL.md, "Stage 3", docs/WEIGHTS.md): feature 0 is τ; for k = 0..K-1,
// feature 1 + 2k is sin(2^k π τ) and 2 + 2k is cos(2^k π τ). The phase is reduced exactly
// first: 2^k π τ = 2π u with u = 2^(k-1) τ, and fract() of a power-of-two multiple is exact in
// fp32, so sin and cos only ever see arguments in [-π, π], where both backends agree to
// rounding (the Vulkan spec bounds sin/cos error only there). Mirrored by time_feature() in runtime/math/motion_math.hpp.
#ifndef TOHO_TIME_EMBEDDING_GLSL
#define TOHO_TIME_EMBEDDING_GLSL

const float TOHO_TWO_PI = 6.283185307179586;

// Feature `feature` (0 .. 2K) of γ(τ).
float time_feature(uint feature, float tau) {
  if (feature == 0u) return tau;
  const uint k = (feature - 1u) >> 1;
  float u = tau * exp2(float(k) - 1.0);
  u -= round(u);  // in [-0.5, 0.5]: same sin and cos
  const float angle = TOHO_TWO_PI * u;
  return (feature & 1u) == 1u ? sin(angle) : cos(angle);
}

#endif
