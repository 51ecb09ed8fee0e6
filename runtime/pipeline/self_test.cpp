#include "toho/self_test.hpp"

#include <algorithm>

#include "runtime/ops/linear/linear_check.hpp"
#include "runtime/ops/linear/linear_plan.hpp"

namespace toho {

bool SelfTestReport::passed() const {
  return !cases.empty() && std::all_of(cases.begin(), cases.end(), [](const SelfTestCase& c) { return c.passed; });
}

SelfTestReport run_linear_self_test(Context& context, LinearVariant variant) {
  constexpr double kTolerance = 1e-5;
  struct Case {
    const char* description;
    LinearParams params;
  };
  std::vector<Case> cases;
  {
    LinearParams p;
    p.batch = 3, p.rows = 7, p.in_features = 63, p.out_features = 33, p.activation = Activation::relu;
    cases.push_back({"shared weights, 3x7 rows, 63->33, relu", p});
  }
  {
    LinearParams p;
    p.batch = 5, p.rows = 9, p.in_features = 17, p.out_features = 13, p.activation = Activation::tanh;
    p.per_item_weights = p.per_item_bias = true;
    p.residual = ResidualMode::after_activation, p.residual_scale = 0.1f;
    cases.push_back({"per-item weights, 5x9 rows, 17->13, tanh, residual after", p});
  }
  {
    LinearParams p;
    p.batch = 2, p.rows = 64, p.in_features = 273, p.out_features = 256, p.activation = Activation::leaky_relu;
    p.per_item_weights = true, p.residual = ResidualMode::before_activation;
    p.x_row_stride = p.w_row_stride = 276;  // padded to vec4
    cases.push_back({"per-item weights, 2x64 rows, 273->256 padded, leaky_relu, residual before", p});
  }

  auto device = make_vulkan_backend(context, {variant});
  auto reference = make_cpu_backend();
  SelfTestReport report;
  report.device = context.caps().name;
  report.variant = to_string(runtime::resolve_linear_variant(context.caps(), variant));
  uint32_t seed = 1;
  for (const auto& c : cases) {
    const auto inputs = runtime::random_linear_inputs(c.params, seed++);
    const auto got = runtime::run_linear(*device, c.params, inputs);
    const auto want = runtime::run_linear(*reference, c.params, inputs);
    const double error = runtime::linear_parity_error(c.params, inputs, got, want);
    report.cases.push_back({c.description, error, error <= kTolerance});
  }
  return report;
}

}  // namespace toho
