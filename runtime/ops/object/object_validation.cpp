#include "runtime/ops/object/object_validation.hpp"

#include <string>

#include "runtime/core/tensor_storage.hpp"
#include "runtime/ops/op_checks.hpp"
#include "toho/error.hpp"

namespace toho::runtime {

void check_object_pose_operands(std::string_view op, const Tensor* touch_objects, const Tensor* rotations,
                                const Tensor* translations, uint32_t rows, uint32_t sequences, const void* backend,
                                std::string_view name) {
  check_operand(op, touch_objects, "touch_objects", uint64_t{sequences} * 12, backend, name);
  check_operand(op, rotations, "rotations", uint64_t{rows} * 9, backend, name);
  check_operand(op, translations, "translations", uint64_t{rows} * 3, backend, name);
  if (rotations->storage() == translations->storage()) fail(op, "rotations and translations must differ");
}

void validate_bps(const BpsParams& p, const BpsOperands& o, const void* backend, std::string_view name) {
  constexpr std::string_view op = "bps_encode";
  if (p.requests == 0 || p.points == 0 || p.basis_points == 0)
    fail(op, "requests, points and basis_points must be > 0");
  if (uint64_t{p.out_column} + p.basis_points > p.out_row_stride) {
    fail(op, "columns " + std::to_string(p.out_column) + ".." +
                 std::to_string(uint64_t{p.out_column} + p.basis_points) + " run past out_row_stride " +
                 std::to_string(p.out_row_stride));
  }
  check_32bit(op, uint64_t{p.requests} * p.points * 3, "points");
  check_32bit(op, uint64_t{p.requests} * p.out_row_stride, "out");
  check_operand(op, o.points, "points", uint64_t{p.requests} * p.points * 3, backend, name);
  check_operand(op, o.rotations, "rotations", uint64_t{p.requests} * 9, backend, name);
  check_operand(op, o.basis, "basis", uint64_t{p.basis_points} * 3, backend, name);
  check_operand(op, o.out, "out", uint64_t{p.requests} * p.out_row_stride, backend, name);
  for (const Tensor* input : {o.points, o.rotations, o.basis}) {
    if (input->storage() == o.out->storage()) fail(op, "out must not alias an input");
  }
}

uint32_t validate_object_motion(const ObjectMotionParams& p, const ObjectMotionOperands& o, const void* backend,
                                std::string_view name) {
  constexpr std::string_view op = "object_motion";
  if (p.rows == 0 || p.sequences == 0) fail(op, "rows and sequences must be > 0");
  if (p.marker_stride < 6) {
    fail(op, "marker_stride " + std::to_string(p.marker_stride) + " < 6 (the palm and five fingertips)");
  }
  const uint32_t largest = check_pieces(op, p.pieces, p.rows, p.sequences);
  check_32bit(op, uint64_t{p.rows} * p.marker_stride * 3, "markers");
  check_operand(op, o.markers, "markers", uint64_t{p.rows} * p.marker_stride * 3, backend, name);
  check_object_pose_operands(op, o.touch_objects, o.rotations, o.translations, p.rows, p.sequences, backend, name);
  return largest;
}

}  // namespace toho::runtime
