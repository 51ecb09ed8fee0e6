#include "runtime/ops/inr/inr_validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "runtime/core/tensor_storage.hpp"
#include "runtime/ops/op_checks.hpp"
#include "toho/error.hpp"

namespace toho::runtime {

void validate_fmm(const FmmParams& p, const FmmOperands& o, const void* backend, std::string_view name) {
  constexpr std::string_view op = "fmm_synthesize";
  if (p.sequences == 0 || p.out_features == 0 || p.in_features == 0 || p.rank == 0) {
    fail(op, "sequences, out_features, in_features and rank must all be > 0");
  }
  if (p.w_row_stride < p.in_features) fail(op, "w_row_stride " + std::to_string(p.w_row_stride) + " < in_features");
  const uint64_t a_end = p.a_offset + uint64_t{p.out_features} * p.rank;
  const uint64_t b_end = p.b_offset + uint64_t{p.rank} * p.in_features;
  const uint64_t db_end = p.db_offset + uint64_t{p.out_features};
  if (std::max({a_end, b_end, db_end}) > p.connector_stride) {
    fail(op, "A, B or db run past the connector_stride of " + std::to_string(p.connector_stride));
  }
  const uint64_t weight = uint64_t{p.sequences} * p.out_features * p.w_row_stride;
  const uint64_t connector = uint64_t{p.sequences} * p.connector_stride;
  check_32bit(op, weight, "weight");
  check_32bit(op, connector, "connector");
  check_operand(op, o.connector, "connector", connector, backend, name);
  check_operand(op, o.w_shared, "w_shared", uint64_t{p.out_features} * p.in_features, backend, name);
  check_operand(op, o.b_shared, "b_shared", p.out_features, backend, name);
  check_operand(op, o.weight, "weight", weight, backend, name);
  check_operand(op, o.bias, "bias", uint64_t{p.sequences} * p.out_features, backend, name);
}

uint32_t validate_inr_layer(const InrLayerParams& p, const InrLayerOperands& o, const void* backend,
                            std::string_view name) {
  constexpr std::string_view op = "inr_layer";
  if (p.out_features == 0 || p.sequences == 0 || p.rows == 0) fail(op, "out_features, sequences and rows must be > 0");
  if (p.activation != Activation::relu && p.activation != Activation::none) fail(op, "activation must be relu or none");
  const uint64_t inputs = uint64_t{p.x_features} + 1 + 2ull * p.time_frequencies;
  if (p.w_row_stride < inputs) {
    fail(op, "w_row_stride " + std::to_string(p.w_row_stride) + " is shorter than the " + std::to_string(inputs) +
                 " inputs (x_features + 1 + 2 * time_frequencies)");
  }
  if (p.y_row_stride < p.out_features) fail(op, "y_row_stride " + std::to_string(p.y_row_stride) + " < out_features");
  if (p.x_features > 0 && p.x_row_stride < p.x_features) fail(op, "x_row_stride < x_features");
  const uint32_t largest = check_pieces(op, p.pieces, p.rows, p.sequences);
  const uint64_t weight = uint64_t{p.sequences} * p.out_features * p.w_row_stride;
  check_32bit(op, weight, "weight");
  check_32bit(op, uint64_t{p.rows} * std::max(p.x_row_stride, p.y_row_stride), "frame buffers");
  if (p.x_features > 0) check_operand(op, o.x, "x", uint64_t{p.rows} * p.x_row_stride, backend, name);
  check_operand(op, o.tau, "tau", p.rows, backend, name);
  check_operand(op, o.weight, "weight", weight, backend, name);
  check_operand(op, o.bias, "bias", uint64_t{p.sequences} * p.out_features, backend, name);
  check_operand(op, o.y, "y", uint64_t{p.rows} * p.y_row_stride, backend, name);
  if (o.x != nullptr && o.x->storage() == o.y->storage()) fail(op, "y must not be x");
  return largest;
}

uint32_t validate_inr_output(const InrOutputParams& p, const InrOutputOperands& o, const void* backend,
                             std::string_view name) {
  constexpr std::string_view op = "inr_output";
  if (p.joints == 0 || p.sequences == 0 || p.rows == 0) fail(op, "joints, sequences and rows must be > 0");
  if (uint64_t{p.y_row_stride} < 6ull * p.joints + 3 + p.contact_count) {
    fail(op, "y_row_stride " + std::to_string(p.y_row_stride) + " is shorter than 6 * joints + 3 + contact_count");
  }
  if (!(p.blend_tau > 0.0f && p.blend_tau <= 0.5f)) fail(op, "blend_tau must be in (0, 0.5]");
  const uint32_t largest = check_pieces(op, p.pieces, p.rows, p.sequences);
  check_32bit(op, uint64_t{p.rows} * p.joints * 9, "rotations");
  check_operand(op, o.y, "y", uint64_t{p.rows} * p.y_row_stride, backend, name);
  check_operand(op, o.tau, "tau", p.rows, backend, name);
  check_operand(op, o.key_rotations, "key_rotations", uint64_t{p.sequences} * 2 * p.joints * 9, backend, name);
  check_operand(op, o.key_translations, "key_translations", uint64_t{p.sequences} * 6, backend, name);
  check_operand(op, o.rotations, "rotations", uint64_t{p.rows} * p.joints * 9, backend, name);
  check_operand(op, o.translations, "translations", uint64_t{p.rows} * 3, backend, name);
  if (p.contact_count > 0) check_operand(op, o.contacts, "contacts", uint64_t{p.rows} * p.contact_count, backend, name);
  return largest;
}

}  // namespace toho::runtime
