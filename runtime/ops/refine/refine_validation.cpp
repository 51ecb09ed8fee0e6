#include "runtime/ops/refine/refine_validation.hpp"

#include <cmath>
#include <iterator>
#include <string>

#include "runtime/core/tensor_storage.hpp"
#include "runtime/ops/object/object_validation.hpp"
#include "runtime/ops/op_checks.hpp"
#include "toho/body.hpp"
#include "toho/error.hpp"

namespace toho::runtime {
namespace {

void check_joint(std::string_view op, uint32_t id, const char* name) {
  if (id >= kBodyJoints) fail(op, std::string("rig.") + name + " " + std::to_string(id) + " is not a joint (< 55)");
}

}  // namespace

void validate_refine_pose(const RefinePoseParams& p, const RefinePoseOperands& o, const void* backend,
                          std::string_view name) {
  constexpr std::string_view op = "refine_pose";
  if (p.rows == 0 || p.sequences == 0) fail(op, "rows and sequences must be > 0");
  if (p.pieces.empty()) fail(op, "no pieces");
  const RefineRig& rig = p.rig;
  for (int side = 0; side < 2; ++side) {
    check_joint(op, rig.hip[side], "hip");
    check_joint(op, rig.knee[side], "knee");
    check_joint(op, rig.ankle[side], "ankle");
  }
  check_joint(op, rig.arm_parent, "arm_parent");
  check_joint(op, rig.shoulder, "shoulder");
  check_joint(op, rig.elbow, "elbow");
  check_joint(op, rig.wrist, "wrist");
  if (rig.palm_marker >= p.marker_stride || uint64_t{rig.foot_marker_first} + 8 > p.marker_stride) {
    fail(op, "the palm marker " + std::to_string(rig.palm_marker) + " and the 8 foot markers from " +
                 std::to_string(rig.foot_marker_first) + " must lie within marker_stride " +
                 std::to_string(p.marker_stride));
  }
  if (rig.palm_marker > 255 || rig.foot_marker_first > 255) fail(op, "marker ids above 255");
  const RefineSettings& s = p.settings;
  for (const auto& [value, what] : {std::pair{s.contact_on, "contact_on"},
                                    {s.contact_off, "contact_off"},
                                    {s.plant_height_on, "plant_height_on"},
                                    {s.plant_height_off, "plant_height_off"},
                                    {s.plant_speed_on, "plant_speed_on"},
                                    {s.plant_speed_off, "plant_speed_off"},
                                    {s.blend_seconds, "blend_seconds"},
                                    {s.reach_seconds, "reach_seconds"},
                                    {s.max_reach, "max_reach"},
                                    {s.max_lean, "max_lean"}}) {
    if (!std::isfinite(value) || value < 0.0f) fail(op, std::string("settings.") + what + " must be finite and >= 0");
  }
  if (s.contact_off > s.contact_on) fail(op, "settings.contact_off must not exceed contact_on");
  if (s.plant_height_off < s.plant_height_on || s.plant_speed_off < s.plant_speed_on) {
    fail(op, "settings.plant_height_off and plant_speed_off must be at least their _on values");
  }
  if (p.sampler_row_stride < 9) fail(op, "sampler_row_stride " + std::to_string(p.sampler_row_stride) + " < 9");
  for (size_t i = 0; i < p.pieces.size(); ++i) {
    const RefinePiece& piece = p.pieces[i];
    const uint64_t rows = uint64_t{piece.approach_rows} + piece.manipulation_rows;
    if (rows == 0) fail(op, "piece " + std::to_string(i) + " has no rows");
    if (piece.sequence >= p.sequences) {
      fail(op, "piece " + std::to_string(i) + " uses sequence " + std::to_string(piece.sequence) + " of " +
                   std::to_string(p.sequences));
    }
    if (piece.first_row + rows > p.rows) {
      fail(op, "piece " + std::to_string(i) + " (rows " + std::to_string(piece.first_row) + ".." +
                   std::to_string(piece.first_row + rows) + ") runs past the " + std::to_string(p.rows) +
                   " rows of the frame buffers");
    }
    if (piece.grid_rows < 2) fail(op, "piece " + std::to_string(i) + " has a plan grid of fewer than 2 rows a segment");
    if (uint64_t{piece.grid_first} + 2ull * piece.grid_rows > p.rows) {
      fail(op, "piece " + std::to_string(i) + "'s plan grid (rows " + std::to_string(piece.grid_first) + ".." +
                   std::to_string(uint64_t{piece.grid_first} + 2ull * piece.grid_rows) + ") runs past the " +
                   std::to_string(p.rows) + " rows of the frame buffers");
    }
  }
  check_32bit(op, uint64_t{p.rows} * kBodyJoints * 12, "transforms");
  check_32bit(op, uint64_t{p.sequences} * p.object_points * 3, "object_points");
  check_operand(op, o.joints, "joints", uint64_t{p.rows} * kBodyJoints * 3, backend, name);
  check_operand(op, o.transforms, "transforms", uint64_t{p.rows} * kBodyJoints * 12, backend, name);
  check_operand(op, o.markers, "markers", uint64_t{p.rows} * p.marker_stride * 3, backend, name);
  check_operand(op, o.contacts, "contacts", uint64_t{p.rows} * 8, backend, name);
  check_operand(op, o.time, "time", p.rows, backend, name);
  check_operand(op, o.touch_objects, "touch_objects", uint64_t{p.sequences} * 12, backend, name);
  check_operand(op, o.sampler_out, "sampler_out", uint64_t{p.sequences} * p.sampler_row_stride, backend, name);
  if (p.object_points > 0) {
    check_operand(op, o.object_points, "object_points", uint64_t{p.sequences} * p.object_points * 3, backend, name);
  }
  check_operand(op, o.rotations, "rotations", uint64_t{p.rows} * kBodyJoints * 9, backend, name);
  check_operand(op, o.translations, "translations", uint64_t{p.rows} * 3, backend, name);
  check_operand(op, o.plan, "plan", uint64_t{p.rows} * kRefinePlan, backend, name);
  check_operand(op, o.summary, "summary", uint64_t{p.sequences} * kRefineSummary, backend, name);
  const Tensor* outputs[] = {o.rotations, o.translations, o.plan, o.summary};
  const Tensor* inputs[] = {o.joints, o.transforms,    o.markers,     o.contacts,
                            o.time,   o.touch_objects, o.sampler_out, p.object_points > 0 ? o.object_points : nullptr};
  for (size_t i = 0; i < std::size(outputs); ++i) {
    for (const Tensor* in : inputs) {
      if (in != nullptr && in->storage() == outputs[i]->storage()) fail(op, "an output aliases an input");
    }
    for (size_t k = 0; k < i; ++k) {
      if (outputs[k]->storage() == outputs[i]->storage()) fail(op, "two outputs share a tensor");
    }
  }
}

uint32_t validate_attach_object(const AttachObjectParams& p, const AttachObjectOperands& o, const void* backend,
                                std::string_view name) {
  constexpr std::string_view op = "attach_object";
  if (p.rows == 0 || p.sequences == 0) fail(op, "rows and sequences must be > 0");
  if (p.wrist >= kBodyJoints) fail(op, "wrist " + std::to_string(p.wrist) + " is not a joint (< 55)");
  const uint32_t largest = check_pieces(op, p.pieces, p.rows, p.sequences);
  check_32bit(op, uint64_t{p.rows} * kBodyJoints * 12, "transforms");
  check_operand(op, o.joints, "joints", uint64_t{p.rows} * kBodyJoints * 3, backend, name);
  check_operand(op, o.transforms, "transforms", uint64_t{p.rows} * kBodyJoints * 12, backend, name);
  check_object_pose_operands(op, o.touch_objects, o.rotations, o.translations, p.rows, p.sequences, backend, name);
  return largest;
}

}  // namespace toho::runtime
