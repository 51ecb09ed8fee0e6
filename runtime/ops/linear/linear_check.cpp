#include "runtime/ops/linear/linear_check.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "toho/error.hpp"

namespace toho::runtime {
namespace {

constexpr float kPaddingValue = 1.0e6f;

// Fills a rows x cols matrix with stride `stride`: values in [-1, 1), padding kPaddingValue.
void fill_strided(std::vector<float>& out, uint64_t elements, uint64_t rows_total, uint64_t cols, uint64_t stride,
                  std::mt19937& rng) {
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  out.assign(elements, kPaddingValue);
  for (uint64_t r = 0; r < rows_total; ++r) {
    for (uint64_t c = 0; c < cols; ++c) {
      if (r * stride + c < elements) out[r * stride + c] = uniform(rng);
    }
  }
}

}  // namespace

LinearInputs random_linear_inputs(const LinearParams& p, uint32_t seed) {
  const LinearLayout l = resolve_linear_layout(p);
  std::mt19937 rng(seed);
  LinearInputs in;
  fill_strided(in.x, l.x_elements, uint64_t{p.batch} * p.rows, p.in_features, l.x_row_stride, rng);
  fill_strided(in.weight, l.w_elements, uint64_t{p.per_item_weights ? p.batch : 1u} * p.out_features, p.in_features,
               l.w_row_stride, rng);
  if (p.has_bias) fill_strided(in.bias, l.bias_elements, 1, l.bias_elements, l.bias_elements, rng);
  if (p.residual != ResidualMode::none) {
    fill_strided(in.residual, l.y_elements, uint64_t{p.batch} * p.rows, p.out_features, l.y_row_stride, rng);
  }
  return in;
}

std::vector<float> run_linear(Backend& backend, const LinearParams& p, const LinearInputs& in, bool residual_in_y) {
  const LinearLayout l = resolve_linear_layout(p);
  Tensor x = backend.create_tensor(l.x_elements);
  Tensor w = backend.create_tensor(l.w_elements);
  Tensor y = backend.create_tensor(l.y_elements);
  Tensor bias, residual;
  backend.write(x, in.x);
  backend.write(w, in.weight);
  if (p.has_bias) {
    bias = backend.create_tensor(l.bias_elements);
    backend.write(bias, in.bias);
  }
  if (p.residual != ResidualMode::none) {
    if (residual_in_y) {
      backend.write(y, in.residual);
    } else {
      residual = backend.create_tensor(l.y_elements);
      backend.write(residual, in.residual);
    }
  }
  LinearOperands ops;
  ops.x = &x;
  ops.weight = &w;
  ops.bias = p.has_bias ? &bias : nullptr;
  ops.residual = p.residual == ResidualMode::none ? nullptr : (residual_in_y ? &y : &residual);
  ops.y = &y;
  backend.linear(p, ops);
  std::vector<float> out(l.y_elements);
  backend.read(y, out);
  return out;
}

double linear_parity_error(const LinearParams& p, const LinearInputs& in, std::span<const float> got,
                           std::span<const float> want) {
  const LinearLayout l = resolve_linear_layout(p);
  if (got.size() != l.y_elements || want.size() != l.y_elements) {
    throw Error("linear_parity_error: results have " + std::to_string(got.size()) + " and " +
                std::to_string(want.size()) + " elements, the layout has " + std::to_string(l.y_elements));
  }
  std::vector<bool> is_output(l.y_elements, false);
  double worst = 0.0;
  for (uint32_t b = 0; b < p.batch; ++b) {
    for (uint32_t r = 0; r < p.rows; ++r) {
      const float* xr = in.x.data() + b * l.x_item_stride + r * l.x_row_stride;
      for (uint32_t c = 0; c < p.out_features; ++c) {
        const float* wr = in.weight.data() + b * l.w_item_stride + c * l.w_row_stride;
        double magnitude = 0.0;
        for (uint32_t k = 0; k < p.in_features; ++k) magnitude += std::fabs(double{xr[k]} * wr[k]);
        if (p.has_bias) magnitude += std::fabs(in.bias[b * l.bias_item_stride + c]);
        const uint64_t i = b * l.y_item_stride + r * l.y_row_stride + c;
        if (p.residual != ResidualMode::none) magnitude += std::fabs(in.residual[i]);
        is_output[i] = true;
        const double diff = std::fabs(double{got[i]} - want[i]);
        const double error = std::isnan(diff) ? INFINITY : diff / std::max(magnitude, 1e-30);
        worst = std::max(worst, error);
      }
    }
  }
  for (uint64_t i = 0; i < l.y_elements; ++i) {
    if (is_output[i]) continue;
    const double diff = std::fabs(double{got[i]} - want[i]);
    worst = std::max(worst, std::isnan(diff) ? INFINITY : diff);
  }
  return worst;
}

}  // namespace toho::runtime
