// Activation functions shared by every kernel that has an activation epilogue.
// The codes match toho::Activation (include/toho/linear.hpp). Each is written in the form
// that stays finite and accurate for large |x|, the same form the cpu backend uses.
#ifndef TOHO_ACTIVATION_GLSL
#define TOHO_ACTIVATION_GLSL

const uint ACT_NONE = 0u;
const uint ACT_RELU = 1u;
const uint ACT_LEAKY_RELU = 2u;  // slope 0.2 (docs/MODEL.md: LReLU)
const uint ACT_SIGMOID = 3u;
const uint ACT_TANH = 4u;
const uint ACT_SOFTPLUS = 5u;

// log(1 + u) for u >= 0 without losing u when 1 + u rounds to 1 (Goldberg's trick).
// `precise` stops the compiler from folding (w - 1) back into u.
float toho_log1p(float u) {
  precise float w = 1.0 + u;
  precise float d = w - 1.0;
  return d == 0.0 ? u : log(w) * (u / d);
}

float toho_activate(uint activation, float x) {
  if (activation == ACT_RELU) return max(x, 0.0);
  if (activation == ACT_LEAKY_RELU) return x >= 0.0 ? x : 0.2 * x;
  if (activation == ACT_SIGMOID) {
    // exp of a non-positive number only: no overflow on either side.
    float e = exp(-abs(x));
    return x >= 0.0 ? 1.0 / (1.0 + e) : e / (1.0 + e);
  }
  if (activation == ACT_TANH) {
    float e = exp(-2.0 * abs(x));
    float t = (1.0 - e) / (1.0 + e);
    return x >= 0.0 ? t : -t;
  }
  if (activation == ACT_SOFTPLUS) return max(x, 0.0) + toho_log1p(exp(-abs(x)));
  return x;
}

#endif
