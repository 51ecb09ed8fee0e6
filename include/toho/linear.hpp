#pragma once
// The batched linear layer, the op every network of the pipeline is built from:
//   Y[b] = act(X[b] · W[b]^T + bias[b])            (residual none)
//   Y[b] = R[b] + residual_scale · act(...)         (residual after activation: INR-GAN blocks)
//   Y[b] = act(X[b] · W[b]^T + bias[b] + R[b])      (residual before activation: GOAL ResBlock)
// X[b] is rows x in_features, W[b] is out_features x in_features (PyTorch layout), Y[b] and
// R[b] are rows x out_features, for b in [0, batch).
#include <cstdint>
#include <string>

namespace toho {

enum class Activation : uint32_t { none = 0, relu, leaky_relu, sigmoid, tanh, softplus };
enum class ResidualMode : uint32_t { none = 0, after_activation, before_activation };

std::string to_string(Activation activation);
std::string to_string(ResidualMode mode);

struct LinearParams {
  uint32_t batch = 1;
  uint32_t rows = 0;
  uint32_t in_features = 0;
  uint32_t out_features = 0;
  Activation activation = Activation::none;
  ResidualMode residual = ResidualMode::none;
  float residual_scale = 1.0f;
  bool has_bias = true;
  bool per_item_weights = false;  // W holds `batch` matrices, else one shared by every item
  bool per_item_bias = false;
  // Row strides in elements; 0 means dense (in_features for X and W, out_features for Y and R).
  // Padding a row to a multiple of 4 lets the vec4 kernels run.
  uint32_t x_row_stride = 0;
  uint32_t w_row_stride = 0;
  uint32_t y_row_stride = 0;
};

// Strides resolved from LinearParams, and the element count each operand needs.
struct LinearLayout {
  uint64_t x_row_stride, w_row_stride, y_row_stride;
  uint64_t x_item_stride, w_item_stride, bias_item_stride, y_item_stride;
  uint64_t x_elements, w_elements, bias_elements, y_elements;
};

// Checks the parameters (zero sizes, strides shorter than rows, 32-bit index overflow) and
// resolves the layout. Throws toho::Error naming the offending field.
LinearLayout resolve_linear_layout(const LinearParams& params);

// Multiply-adds counted as 2 FLOPs, the epilogue not counted.
double linear_flops(const LinearParams& params);

}  // namespace toho
