#include "runtime/ops/request/request_validation.hpp"

#include <string>

#include "runtime/core/tensor_storage.hpp"
#include "runtime/ops/op_checks.hpp"
#include "toho/error.hpp"

namespace toho::runtime {

void validate_object_placement(const ObjectPlacementParams& p, const ObjectPlacementOperands& o, const void* backend,
                               std::string_view name) {
  constexpr std::string_view op = "object_placement";
  if (p.requests == 0) fail(op, "requests must be > 0");
  if (p.sampler_row_stride < 9) fail(op, "sampler_row_stride " + std::to_string(p.sampler_row_stride) + " < 9");
  if (uint64_t{p.goal_t_column} + 3 > p.goal_row_stride) fail(op, "goal_t_column + 3 runs past goal_row_stride");
  check_32bit(op, 2ull * p.requests * p.goal_row_stride, "goal_input");
  check_operand(op, o.sampler_out, "sampler_out", uint64_t{p.requests} * p.sampler_row_stride, backend, name);
  check_operand(op, o.initial, "initial", uint64_t{p.requests} * 12, backend, name);
  check_operand(op, o.goal_input, "goal_input", 2ull * p.requests * p.goal_row_stride, backend, name);
  check_operand(op, o.bps_rotations, "bps_rotations", 2ull * p.requests * 9, backend, name);
}

void validate_segment_keyframes(const SegmentKeyframesParams& p, const SegmentKeyframesOperands& o, const void* backend,
                                std::string_view name) {
  constexpr std::string_view op = "segment_keyframes";
  if (p.requests == 0 || p.joints == 0) fail(op, "requests and joints must be > 0");
  const uint64_t pose = 6ull * p.joints;
  if (p.goal_row_stride < pose + 3)
    fail(op, "goal_row_stride " + std::to_string(p.goal_row_stride) + " < 6 joints + 3");
  const uint64_t segments = 2ull * p.requests;
  check_32bit(op, segments * 2 * p.joints * 9, "key_rotations");
  check_operand(op, o.goal_out, "goal_out", segments * p.goal_row_stride, backend, name);
  check_operand(op, o.start, "start", uint64_t{p.requests} * (pose + 3), backend, name);
  check_operand(op, o.rest_joints, "rest_joints", uint64_t{p.requests} * p.joints * 3, backend, name);
  check_operand(op, o.x_h, "x_h", segments * (2 * pose + 3), backend, name);
  check_operand(op, o.key_rotations, "key_rotations", segments * 2 * p.joints * 9, backend, name);
  check_operand(op, o.key_translations, "key_translations", segments * 6, backend, name);
  check_operand(op, o.frames, "frames", segments * 4, backend, name);
}

uint32_t validate_segment_to_canonical(const SegmentToCanonicalParams& p, const SegmentToCanonicalOperands& o,
                                       const void* backend, std::string_view name) {
  constexpr std::string_view op = "segment_to_canonical";
  if (p.rows == 0 || p.requests == 0 || p.joints == 0) fail(op, "rows, requests and joints must be > 0");
  const uint32_t largest = check_pieces(op, p.pieces, p.rows, 2 * p.requests);
  check_32bit(op, uint64_t{p.rows} * p.joints * 9, "rotations");
  check_operand(op, o.frames, "frames", 2ull * p.requests * 4, backend, name);
  check_operand(op, o.rest_joints, "rest_joints", uint64_t{p.requests} * p.joints * 3, backend, name);
  check_operand(op, o.rotations, "rotations", uint64_t{p.rows} * p.joints * 9, backend, name);
  check_operand(op, o.translations, "translations", uint64_t{p.rows} * 3, backend, name);
  return largest;
}

}  // namespace toho::runtime
