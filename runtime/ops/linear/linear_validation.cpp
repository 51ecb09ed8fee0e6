#include "runtime/ops/linear/linear_validation.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "runtime/core/tensor_storage.hpp"
#include "toho/error.hpp"

namespace toho {

std::string to_string(Activation activation) {
  switch (activation) {
    case Activation::none:
      return "none";
    case Activation::relu:
      return "relu";
    case Activation::leaky_relu:
      return "leaky_relu";
    case Activation::sigmoid:
      return "sigmoid";
    case Activation::tanh:
      return "tanh";
    case Activation::softplus:
      return "softplus";
  }
  return "activation(" + std::to_string(static_cast<uint32_t>(activation)) + ")";
}

std::string to_string(ResidualMode mode) {
  switch (mode) {
    case ResidualMode::none:
      return "none";
    case ResidualMode::after_activation:
      return "after_activation";
    case ResidualMode::before_activation:
      return "before_activation";
  }
  return "residual(" + std::to_string(static_cast<uint32_t>(mode)) + ")";
}

namespace {

[[noreturn]] void fail(const std::string& what) { throw Error("linear: " + what); }

uint64_t stride_or_dense(uint32_t stride, uint32_t dense, const char* field, const char* dense_field) {
  if (stride == 0) return dense;
  if (stride < dense) {
    fail(std::string(field) + " " + std::to_string(stride) + " is shorter than " + dense_field + " " +
         std::to_string(dense));
  }
  return stride;
}

}  // namespace

LinearLayout resolve_linear_layout(const LinearParams& p) {
  if (p.batch == 0) fail("batch is 0");
  if (p.rows == 0) fail("rows is 0");
  if (p.in_features == 0) fail("in_features is 0");
  if (p.out_features == 0) fail("out_features is 0");
  if (static_cast<uint32_t>(p.activation) > static_cast<uint32_t>(Activation::softplus)) {
    fail("unknown activation code " + std::to_string(static_cast<uint32_t>(p.activation)));
  }
  if (static_cast<uint32_t>(p.residual) > static_cast<uint32_t>(ResidualMode::before_activation)) {
    fail("unknown residual mode code " + std::to_string(static_cast<uint32_t>(p.residual)));
  }
  if (!std::isfinite(p.residual_scale)) fail("residual_scale is not finite");
  if (p.per_item_bias && !p.has_bias) fail("per_item_bias is set but has_bias is not");

  LinearLayout l{};
  l.x_row_stride = stride_or_dense(p.x_row_stride, p.in_features, "x_row_stride", "in_features");
  l.w_row_stride = stride_or_dense(p.w_row_stride, p.in_features, "w_row_stride", "in_features");
  l.y_row_stride = stride_or_dense(p.y_row_stride, p.out_features, "y_row_stride", "out_features");
  l.x_item_stride = p.rows * l.x_row_stride;
  l.y_item_stride = p.rows * l.y_row_stride;
  l.w_item_stride = p.per_item_weights ? p.out_features * l.w_row_stride : 0;
  l.bias_item_stride = p.per_item_bias ? p.out_features : 0;
  // The last item's last row needs only its used columns, not a full padded row.
  auto extent = [](uint64_t items, uint64_t item_stride, uint64_t rows, uint64_t row_stride, uint64_t cols) {
    return (items - 1) * item_stride + (rows - 1) * row_stride + cols;
  };
  l.x_elements = extent(p.batch, l.x_item_stride, p.rows, l.x_row_stride, p.in_features);
  l.y_elements = extent(p.batch, l.y_item_stride, p.rows, l.y_row_stride, p.out_features);
  l.w_elements =
      extent(p.per_item_weights ? p.batch : 1, l.w_item_stride, p.out_features, l.w_row_stride, p.in_features);
  l.bias_elements = p.has_bias ? (p.per_item_bias ? uint64_t{p.batch} * p.out_features : p.out_features) : 0;
  // Kernels index with 32-bit integers.
  constexpr uint64_t limit = std::numeric_limits<uint32_t>::max();
  const std::pair<uint64_t, const char*> sizes[] = {
      {l.x_elements, "x"}, {l.w_elements, "weight"}, {l.y_elements, "y"}, {l.bias_elements, "bias"}};
  for (const auto& [elements, name] : sizes) {
    if (elements > limit)
      fail(std::string(name) + " needs " + std::to_string(elements) + " elements, over the 2^32-1 limit");
  }
  return l;
}

double linear_flops(const LinearParams& p) {
  return 2.0 * p.batch * static_cast<double>(p.rows) * p.in_features * p.out_features;
}

}  // namespace toho

namespace toho::runtime {
namespace {

bool same(const Tensor* a, const Tensor* b) { return a && b && a->storage() == b->storage(); }

}  // namespace

LinearParams fold_shared_weight_batch(const LinearParams& params) {
  const uint64_t rows = uint64_t{params.batch} * params.rows;
  if (params.batch == 1 || params.per_item_weights || params.per_item_bias ||
      rows > std::numeric_limits<uint32_t>::max()) {
    return params;
  }
  LinearParams folded = params;
  folded.rows = static_cast<uint32_t>(rows);
  folded.batch = 1;
  return folded;
}

void validate_linear_operands(const LinearParams& params, const LinearLayout& layout, const LinearOperands& ops,
                              const void* identity, std::string_view backend_name) {
  check_operand("linear", ops.x, "x", layout.x_elements, identity, backend_name);
  check_operand("linear", ops.weight, "weight", layout.w_elements, identity, backend_name);
  check_operand("linear", ops.y, "y", layout.y_elements, identity, backend_name);
  if (params.has_bias) {
    check_operand("linear", ops.bias, "bias", layout.bias_elements, identity, backend_name);
  } else if (ops.bias != nullptr) {
    fail("a bias tensor was given but params.has_bias is false");
  }
  if (params.residual != ResidualMode::none) {
    check_operand("linear", ops.residual, "residual", layout.y_elements, identity, backend_name);
  } else if (ops.residual != nullptr) {
    fail("a residual tensor was given but params.residual is none");
  }
  if (same(ops.y, ops.x) || same(ops.y, ops.weight) || same(ops.y, ops.bias)) {
    fail("y must not be the same tensor as x, weight or bias (residual may be y)");
  }
}

}  // namespace toho::runtime
