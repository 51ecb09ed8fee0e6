#include "runtime/ops/body/body_validation.hpp"

#include <string>

#include "runtime/core/tensor_storage.hpp"
#include "runtime/ops/op_checks.hpp"
#include "toho/error.hpp"

namespace toho::runtime {

void validate_rot6d(const Rot6dParams& p, const Rot6dOperands& o, const void* backend, std::string_view name) {
  constexpr std::string_view op = "rot6d_to_matrix";
  if (p.count == 0) fail(op, "count must be > 0");
  check_32bit(op, uint64_t{p.count} * 9, "matrices");
  check_operand(op, o.rot6d, "rot6d", uint64_t{p.count} * 6, backend, name);
  check_operand(op, o.matrices, "matrices", uint64_t{p.count} * 9, backend, name);
  if (o.rot6d->storage() == o.matrices->storage()) fail(op, "matrices must not be rot6d");
}

uint32_t validate_forward_kinematics(const ForwardKinematicsParams& p, const ForwardKinematicsOperands& o,
                                     const void* backend, std::string_view name) {
  constexpr std::string_view op = "forward_kinematics";
  if (p.rows == 0 || p.sequences == 0) fail(op, "rows and sequences must be > 0");
  if (p.parents.size() != kBodyJoints) {
    fail(op, "parents has " + std::to_string(p.parents.size()) + " entries, expected " + std::to_string(kBodyJoints));
  }
  if (p.parents[0] != -1) fail(op, "parents[0] (the root) must be -1, not " + std::to_string(p.parents[0]));
  for (size_t j = 1; j < p.parents.size(); ++j) {
    if (p.parents[j] < 0 || p.parents[j] >= static_cast<int32_t>(j)) {
      fail(op, "parents[" + std::to_string(j) + "] = " + std::to_string(p.parents[j]) +
                   "; each parent must come before its child");
    }
  }
  const uint32_t largest = check_pieces(op, p.pieces, p.rows, p.sequences);
  check_32bit(op, uint64_t{p.rows} * kBodyJoints * 12, "transforms");
  check_operand(op, o.rotations, "rotations", uint64_t{p.rows} * kBodyJoints * 9, backend, name);
  check_operand(op, o.translations, "translations", uint64_t{p.rows} * 3, backend, name);
  check_operand(op, o.rest_joints, "rest_joints", uint64_t{p.sequences} * kBodyJoints * 3, backend, name);
  check_operand(op, o.joints, "joints", uint64_t{p.rows} * kBodyJoints * 3, backend, name);
  check_operand(op, o.transforms, "transforms", uint64_t{p.rows} * kBodyJoints * 12, backend, name);
  if (p.pose_features) {
    check_operand(op, o.pose_features, "pose_features", uint64_t{p.rows} * kPoseFeatures, backend, name);
  }
  return largest;
}

uint32_t validate_skin(const SkinParams& p, const SkinOperands& o, const void* backend, std::string_view name) {
  constexpr std::string_view op = "skin";
  if (p.rows == 0 || p.sequences == 0 || p.vertices == 0 || p.influences == 0) {
    fail(op, "rows, sequences, vertices and influences must be > 0");
  }
  if (p.influences > kBodyJoints) {
    fail(op,
         "influences " + std::to_string(p.influences) + " is more than the " + std::to_string(kBodyJoints) + " joints");
  }
  const uint32_t largest = check_pieces(op, p.pieces, p.rows, p.sequences);
  const uint64_t posed = uint64_t{p.rows} * p.vertices * 3;
  check_32bit(op, posed, "posed");
  check_32bit(op, uint64_t{p.sequences} * p.vertices * 3, "shaped");
  check_operand(op, o.shaped, "shaped", uint64_t{p.sequences} * p.vertices * 3, backend, name);
  check_operand(op, o.influence_joints, "influence_joints", uint64_t{p.vertices} * p.influences, backend, name);
  check_operand(op, o.influence_weights, "influence_weights", uint64_t{p.vertices} * p.influences, backend, name);
  if (p.pose_offsets) check_operand(op, o.pose_offsets, "pose_offsets", posed, backend, name);
  check_operand(op, o.transforms, "transforms", uint64_t{p.rows} * kBodyJoints * 12, backend, name);
  check_operand(op, o.posed, "posed", posed, backend, name);
  for (const Tensor* input : {o.shaped, o.transforms, o.pose_offsets}) {
    if (input != nullptr && input->valid() && input->storage() == o.posed->storage()) {
      fail(op, "posed must not alias an input");
    }
  }
  return largest;
}

}  // namespace toho::runtime
