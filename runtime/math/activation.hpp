#pragma once
// The cpu backend's activations: the same formulas as kernels/common/activation.glsl, so that both
// backends agree to rounding for every input, large |x| included.
#include <cmath>

#include "toho/linear.hpp"

namespace toho::runtime {

inline float activate(Activation activation, float x) {
  switch (activation) {
    case Activation::none:
      return x;
    case Activation::relu:
      return x > 0.0f ? x : 0.0f;
    case Activation::leaky_relu:
      return x >= 0.0f ? x : 0.2f * x;
    case Activation::sigmoid: {
      const float e = std::exp(-std::fabs(x));
      return x >= 0.0f ? 1.0f / (1.0f + e) : e / (1.0f + e);
    }
    case Activation::tanh:
      return std::tanh(x);
    case Activation::softplus:
      return std::fmax(x, 0.0f) + std::log1p(std::exp(-std::fabs(x)));
  }
  return x;
}

}  // namespace toho::runtime
