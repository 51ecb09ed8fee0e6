// The cpu backend against a plain double-precision loop: the reference is itself checked.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime/math/activation.hpp"
#include "runtime/ops/linear/linear_check.hpp"
#include "toho/toho.hpp"

namespace toho {
namespace {

std::vector<float> naive_linear(const LinearParams& p, const runtime::LinearInputs& in, bool residual_in_y) {
  const LinearLayout l = resolve_linear_layout(p);
  std::vector<float> y(l.y_elements, 0.0f);
  if (residual_in_y) y = in.residual;
  for (uint32_t b = 0; b < p.batch; ++b) {
    for (uint32_t r = 0; r < p.rows; ++r) {
      for (uint32_t c = 0; c < p.out_features; ++c) {
        double sum = 0.0;
        for (uint32_t k = 0; k < p.in_features; ++k) {
          sum += double{in.x[b * l.x_item_stride + r * l.x_row_stride + k]} *
                 in.weight[b * l.w_item_stride + c * l.w_row_stride + k];
        }
        if (p.has_bias) sum += in.bias[b * l.bias_item_stride + c];
        const uint64_t i = b * l.y_item_stride + r * l.y_row_stride + c;
        if (p.residual == ResidualMode::before_activation) sum += in.residual[i];
        float v = runtime::activate(p.activation, static_cast<float>(sum));
        if (p.residual == ResidualMode::after_activation) v = in.residual[i] + p.residual_scale * v;
        y[i] = v;
      }
    }
  }
  return y;
}

void expect_matches_naive(const LinearParams& p, bool residual_in_y = false, int threads = 0) {
  auto cpu = make_cpu_backend({threads});
  const auto inputs = runtime::random_linear_inputs(p, 9);
  const auto got = runtime::run_linear(*cpu, p, inputs, residual_in_y);
  EXPECT_LE(runtime::linear_parity_error(p, inputs, got, naive_linear(p, inputs, residual_in_y)), 1e-5);
}

TEST(CpuBackend, SharedWeightsMatchNaiveLoop) {
  LinearParams p;
  p.batch = 3, p.rows = 33, p.in_features = 65, p.out_features = 17, p.activation = Activation::softplus;
  expect_matches_naive(p);
}

TEST(CpuBackend, PerItemWeightsMatchNaiveLoop) {
  LinearParams p;
  p.batch = 7, p.rows = 5, p.in_features = 13, p.out_features = 9, p.per_item_weights = p.per_item_bias = true;
  p.activation = Activation::sigmoid;
  expect_matches_naive(p);
  expect_matches_naive(p, false, 1);
}

TEST(CpuBackend, ResidualInPlaceMatchesNaiveLoop) {
  LinearParams p;
  p.batch = 2, p.rows = 6, p.in_features = 10, p.out_features = 10, p.per_item_weights = true;
  p.residual = ResidualMode::after_activation, p.residual_scale = 0.25f, p.activation = Activation::relu;
  expect_matches_naive(p, true);
  p.batch = 1;  // the single-GEMM path
  expect_matches_naive(p, true);
  p.residual = ResidualMode::before_activation;
  expect_matches_naive(p, true);
}

TEST(CpuBackend, PaddedStridesLeavePaddingUntouched) {
  LinearParams p;
  p.batch = 2, p.rows = 4, p.in_features = 5, p.out_features = 3, p.per_item_weights = true;
  p.x_row_stride = 8, p.w_row_stride = 6, p.y_row_stride = 7;
  expect_matches_naive(p);
}

TEST(CpuBackend, ActivationsStayFiniteForLargeInputs) {
  for (auto act : {Activation::sigmoid, Activation::tanh, Activation::softplus}) {
    for (float x : {-1e4f, -90.0f, 0.0f, 90.0f, 1e4f}) {
      EXPECT_TRUE(std::isfinite(runtime::activate(act, x))) << to_string(act) << "(" << x << ")";
    }
  }
  EXPECT_FLOAT_EQ(runtime::activate(Activation::softplus, -30.0f), std::exp(-30.0f));
  EXPECT_FLOAT_EQ(runtime::activate(Activation::leaky_relu, -2.0f), -0.4f);
}

}  // namespace
}  // namespace toho
