#include "runtime/backends/vulkan/vulkan_backend.hpp"

#include <algorithm>
#include <cstring>
#include <vector>

#include "runtime/backends/vulkan/op_buffers.hpp"
#include "runtime/backends/vulkan/vulkan_tensor_storage.hpp"
#include "runtime/ops/body/body_plan.hpp"
#include "runtime/ops/body/body_validation.hpp"
#include "runtime/ops/inr/inr_plan.hpp"
#include "runtime/ops/inr/inr_validation.hpp"
#include "runtime/ops/linear/linear_validation.hpp"
#include "runtime/ops/object/object_plan.hpp"
#include "runtime/ops/object/object_validation.hpp"
#include "runtime/ops/refine/refine_plan.hpp"
#include "runtime/ops/refine/refine_validation.hpp"
#include "runtime/ops/request/request_plan.hpp"
#include "runtime/ops/request/request_validation.hpp"
#include "toho/error.hpp"
#include "toho_kernels/shaders.hpp"

namespace toho {
namespace runtime {
namespace {

template <typename Push>
std::span<const std::byte> bytes_of(const Push& push) {
  return {reinterpret_cast<const std::byte*>(&push), sizeof(push)};
}

uint32_t ceil_div(uint64_t a, uint64_t b) { return static_cast<uint32_t>((a + b - 1) / b); }

}  // namespace

template <typename Push>
void VulkanBackend::dispatch(const OpBuffers& buffers, const engine::ComputePipeline& pipeline, const Push& push,
                             std::array<uint32_t, 3> groups) {
  buffers.check(pipeline, sizeof(push));
  stream_.dispatch(pipeline, buffers.bindings(), bytes_of(push), groups);
  buffers.keep_alive(stream_);
}

template <typename Push>
void VulkanBackend::dispatch_items(const OpBuffers& buffers, const engine::ComputePipeline& pipeline, Push push,
                                   uint32_t Push::*base, uint32_t items, int axis, std::array<uint32_t, 3> groups,
                                   uint32_t base_per_item) {
  buffers.check(pipeline, sizeof(push));
  const uint32_t per_dispatch = device_.caps().max_workgroup_count[axis];
  for (uint32_t first = 0; first < items; first += per_dispatch) {
    push.*base = first * base_per_item;
    groups[axis] = std::min(per_dispatch, items - first);
    stream_.dispatch(pipeline, buffers.bindings(), bytes_of(push), groups);
  }
  buffers.keep_alive(stream_);
}

VulkanBackend::VulkanBackend(Context& context, const VulkanBackendOptions& options, const LinearTiling& tiling)
    : device_(engine::device_of(context)), options_(options), tiling_(tiling), stream_(device_) {}

std::string VulkanBackend::name() const {
  return "vulkan (" + device_.caps().name + ", linear " +
         to_string(resolve_linear_variant(device_.caps(), options_.linear_variant)) + ")";
}

Tensor VulkanBackend::create_tensor(size_t elements) {
  if (elements == 0) throw Error("vulkan backend: cannot create a tensor of 0 elements");
  const auto& arena = device_.tensor_arena();
  const engine::BufferSlice slice = arena->allocate(elements * sizeof(float));
  auto storage = std::make_shared<VulkanTensorStorage>(this, elements, arena, slice);
  // New tensors read as zeros on every path, like the cpu backend's.
  if (slice.mapped) {
    std::memset(slice.mapped + slice.offset, 0, slice.size);
  } else {
    std::vector<float> zeros(elements, 0.0f);
    write(Tensor(storage), zeros);
  }
  return Tensor(std::move(storage));
}

void VulkanBackend::write(const Tensor& tensor, std::span<const float> data) {
  const auto& slice =
      static_cast<VulkanTensorStorage&>(checked_host_transfer(tensor, this, data.size(), "vulkan", "write")).slice();
  if (data.empty()) return;
  const uint64_t bytes = data.size_bytes();
  if (slice.mapped) {
    // Recorded or running commands that use this tensor must see the old contents: let them finish.
    if (stream_.recording_touches(slice)) {
      stream_.submit_and_wait();
    } else if (stream_.in_flight_touches(slice)) {
      stream_.wait_in_flight();
    }
    std::memcpy(slice.mapped + slice.offset, data.data(), bytes);
    return;
  }
  auto& staging = device_.staging_arena();
  const engine::BufferSlice upload = staging.allocate(bytes);
  std::memcpy(upload.mapped + upload.offset, data.data(), bytes);
  stream_.copy(upload, slice, bytes);
  stream_.after_completion([&staging, upload] { staging.release(upload); });
}

void VulkanBackend::read(const Tensor& tensor, std::span<float> data) {
  const auto& slice =
      static_cast<VulkanTensorStorage&>(checked_host_transfer(tensor, this, data.size(), "vulkan", "read")).slice();
  if (data.empty()) return;
  const uint64_t bytes = data.size_bytes();
  if (slice.mapped) {
    // Waits only for the work this tensor depends on: a batch already in flight that wrote it
    // need not hold back what is being recorded now.
    if (stream_.recording_touches(slice)) {
      stream_.submit_and_wait();
    } else if (stream_.in_flight_touches(slice)) {
      stream_.wait_in_flight();
    }
    std::memcpy(data.data(), slice.mapped + slice.offset, bytes);
    return;
  }
  auto& staging = device_.staging_arena();
  const engine::BufferSlice download = staging.allocate(bytes);
  stream_.copy(slice, download, bytes);
  try {
    stream_.submit_and_wait();
  } catch (...) {
    staging.release(download);
    throw;
  }
  std::memcpy(data.data(), download.mapped + download.offset, bytes);
  staging.release(download);
}

LinearPlan VulkanBackend::plan(const LinearParams& params) const {
  return plan_linear(device_.caps(), options_.linear_variant, tiling_, params);
}

void VulkanBackend::linear(const LinearParams& params, const LinearOperands& ops) {
  const LinearLayout layout = resolve_linear_layout(params);
  validate_linear_operands(params, layout, ops, this, "vulkan");
  const LinearPlan linear_plan = plan(params);
  const auto& pipeline = device_.pipelines().get(*linear_plan.shader, linear_plan.interface, linear_plan.constants);
  // Absent bias and residual bind x: a valid, read-only buffer the kernel never touches there.
  OpBuffers buffers("linear");
  buffers.read(ops.x)
      .stand_in_for_absent()
      .read(ops.weight)
      .read_if(params.has_bias, ops.bias)
      .read_if(params.residual != ResidualMode::none, ops.residual)
      .write(ops.y);
  dispatch_items(buffers, pipeline, linear_plan.push, &LinearPushConstants::item_base, linear_plan.items, 1,
                 {linear_plan.groups_x, 0, 1});
}

Tensor VulkanBackend::upload_pieces(std::span<const FramePiece> pieces) {
  static_assert(sizeof(FramePiece) == 3 * sizeof(uint32_t));
  return upload_words({reinterpret_cast<const uint32_t*>(pieces.data()), 3 * pieces.size()});
}

Tensor VulkanBackend::upload_words(std::span<const uint32_t> words) {
  // The words travel as floats bit for bit (memcpy, no arithmetic); the kernels read them as uint.
  std::vector<float> floats(words.size());
  std::memcpy(floats.data(), words.data(), words.size_bytes());
  Tensor tensor = create_tensor(floats.size());
  write(tensor, floats);
  stream_.keep_alive(tensor.shared_storage());
  return tensor;
}

void VulkanBackend::fmm_synthesize(const FmmParams& p, const FmmOperands& o) {
  validate_fmm(p, o, this, "vulkan");
  OpBuffers buffers("fmm_synthesize");
  buffers.read(o.connector).read(o.w_shared).read(o.b_shared).write(o.weight).write(o.bias);
  const auto& pipeline = device_.pipelines().get(kernels::fmm_synthesize, buffers.interface<FmmPushConstants>(), {});
  const FmmPushConstants push{.out_features = p.out_features,
                              .in_features = p.in_features,
                              .w_row_stride = p.w_row_stride,
                              .rank = p.rank,
                              .connector_stride = p.connector_stride,
                              .a_offset = p.a_offset,
                              .b_offset = p.b_offset,
                              .db_offset = p.db_offset,
                              .sequence_base = 0};
  dispatch_items(buffers, pipeline, push, &FmmPushConstants::sequence_base, p.sequences, 1,
                 {ceil_div(uint64_t{p.out_features} * p.w_row_stride, kFmmWorkgroup), 0, 1});
}

void VulkanBackend::inr_layer(const InrLayerParams& p, const InrLayerOperands& o) {
  const uint32_t largest = validate_inr_layer(p, o, this, "vulkan");
  const InrLayerTiling tiling = inr_layer_tiling(device_.caps());
  const bool vec4_k = p.x_features % 4 == 0 && p.x_row_stride % 4 == 0 && p.w_row_stride % 4 == 0;
  const Tensor pieces = upload_pieces(p.pieces);
  // Without x features the binding gets the tau buffer; the kernel reads no x then.
  OpBuffers buffers("inr_layer");
  buffers.read_if(p.x_features > 0, o.x)
      .read(o.tau)
      .stand_in_for_absent()
      .read(&pieces)
      .read(o.weight)
      .read(o.bias)
      .write(o.y);
  const auto& pipeline = device_.pipelines().get(kernels::inr_layer, buffers.interface<InrLayerPushConstants>(),
                                                 inr_layer_constants(tiling, vec4_k));
  const InrLayerPushConstants push{.out_features = p.out_features,
                                   .x_features = p.x_features,
                                   .time_features = 1 + 2 * p.time_frequencies,
                                   .x_row_stride = p.x_row_stride,
                                   .w_row_stride = p.w_row_stride,
                                   .y_row_stride = p.y_row_stride,
                                   .piece_base = 0,
                                   .activation = static_cast<uint32_t>(p.activation)};
  const uint32_t groups_x =
      ceil_div(largest, tiling.tile_m) * ceil_div(p.out_features, uint64_t{tiling.workgroup} * tiling.tile_n);
  const auto piece_count = static_cast<uint32_t>(p.pieces.size());
  dispatch_items(buffers, pipeline, push, &InrLayerPushConstants::piece_base, piece_count, 1, {groups_x, 0, 1});
}

void VulkanBackend::inr_output(const InrOutputParams& p, const InrOutputOperands& o) {
  const uint32_t largest = validate_inr_output(p, o, this, "vulkan");
  const Tensor pieces = upload_pieces(p.pieces);
  // Without contacts the binding gets the rotations buffer; the kernel writes no contact then.
  OpBuffers buffers("inr_output");
  buffers.read(o.y)
      .read(o.tau)
      .read(&pieces)
      .read(o.key_rotations)
      .read(o.key_translations)
      .write(o.rotations)
      .stand_in_for_absent()
      .write(o.translations)
      .write_if(p.contact_count > 0, o.contacts);
  const auto& pipeline = device_.pipelines().get(kernels::inr_output, buffers.interface<InrOutputPushConstants>(), {});
  const InrOutputPushConstants push{.joints = p.joints,
                                    .y_row_stride = p.y_row_stride,
                                    .contact_count = p.contact_count,
                                    .piece_base = 0,
                                    .blend_tau = p.blend_tau};
  const auto piece_count = static_cast<uint32_t>(p.pieces.size());
  dispatch_items(buffers, pipeline, push, &InrOutputPushConstants::piece_base, piece_count, 1,
                 {ceil_div(largest, kOutputWorkgroup), 0, 1});
}

void VulkanBackend::rot6d_to_matrix(const Rot6dParams& p, const Rot6dOperands& o) {
  validate_rot6d(p, o, this, "vulkan");
  OpBuffers buffers("rot6d_to_matrix");
  buffers.read(o.rot6d).write(o.matrices);
  const auto& pipeline = device_.pipelines().get(kernels::rot6d_to_matrix, buffers.interface<Rot6dPushConstants>(), {});
  // The kernel's base counts rotations: each workgroup of the grid covers kBodyWorkgroup of them.
  const Rot6dPushConstants push{.count = p.count, .base = 0};
  dispatch_items(buffers, pipeline, push, &Rot6dPushConstants::base, ceil_div(p.count, kBodyWorkgroup), 0, {0, 1, 1},
                 kBodyWorkgroup);
}

void VulkanBackend::forward_kinematics(const ForwardKinematicsParams& p, const ForwardKinematicsOperands& o) {
  const uint32_t largest = validate_forward_kinematics(p, o, this, "vulkan");
  const Tensor pieces = upload_pieces(p.pieces);
  const Tensor parents = upload_words({reinterpret_cast<const uint32_t*>(p.parents.data()), p.parents.size()});
  // Without pose features the binding gets the joints buffer; the kernel writes none then.
  OpBuffers buffers("forward_kinematics");
  buffers.read(o.rotations)
      .read(o.translations)
      .read(o.rest_joints)
      .read(&pieces)
      .read(&parents)
      .write(o.joints)
      .stand_in_for_absent()
      .read_write(o.transforms)
      .write_if(p.pose_features, o.pose_features);
  const auto& pipeline =
      device_.pipelines().get(kernels::forward_kinematics, buffers.interface<ForwardKinematicsPushConstants>(), {});
  const ForwardKinematicsPushConstants push{.piece_base = 0, .write_pose_features = p.pose_features ? 1u : 0u};
  const auto piece_count = static_cast<uint32_t>(p.pieces.size());
  dispatch_items(buffers, pipeline, push, &ForwardKinematicsPushConstants::piece_base, piece_count, 1,
                 {ceil_div(largest, kBodyWorkgroup), 0, 1});
}

void VulkanBackend::skin(const SkinParams& p, const SkinOperands& o) {
  validate_skin(p, o, this, "vulkan");
  // The grid's y is the row within a piece: longer pieces are cut to the device's limit.
  const uint32_t max_rows = device_.caps().max_workgroup_count[1];
  std::vector<FramePiece> cut;
  for (const FramePiece& piece : p.pieces) {
    for (uint32_t done = 0; done < piece.rows; done += max_rows) {
      cut.push_back({piece.sequence, piece.first_row + done, std::min(max_rows, piece.rows - done)});
    }
  }
  uint32_t largest = 0;
  for (const FramePiece& piece : cut) largest = std::max(largest, piece.rows);
  const Tensor pieces = upload_pieces(cut);
  // Without pose offsets the binding gets the shaped buffer; the kernel reads none then.
  OpBuffers buffers("skin");
  buffers.read(o.shaped)
      .stand_in_for_absent()
      .read(o.influence_joints)
      .read(o.influence_weights)
      .read_if(p.pose_offsets, o.pose_offsets)
      .read(o.transforms)
      .read(&pieces)
      .write(o.posed);
  const auto& pipeline = device_.pipelines().get(kernels::skin_vertices, buffers.interface<SkinPushConstants>(), {});
  const SkinPushConstants push{.vertices = p.vertices,
                               .influences = p.influences,
                               .has_pose_offsets = p.pose_offsets ? 1u : 0u,
                               .piece_base = 0};
  const auto piece_count = static_cast<uint32_t>(cut.size());
  dispatch_items(buffers, pipeline, push, &SkinPushConstants::piece_base, piece_count, 2,
                 {ceil_div(p.vertices, kBodyWorkgroup), largest, 0});
}

void VulkanBackend::bps_encode(const BpsParams& p, const BpsOperands& o) {
  validate_bps(p, o, this, "vulkan");
  OpBuffers buffers("bps_encode");
  buffers.read(o.points).read(o.rotations).read(o.basis).write(o.out);
  const auto& pipeline = device_.pipelines().get(kernels::bps_encode, buffers.interface<BpsPushConstants>(), {});
  const BpsPushConstants push{.points = p.points,
                              .basis_points = p.basis_points,
                              .out_row_stride = p.out_row_stride,
                              .out_column = p.out_column,
                              .request_base = 0};
  dispatch_items(buffers, pipeline, push, &BpsPushConstants::request_base, p.requests, 1,
                 {ceil_div(p.basis_points, kObjectWorkgroup), 0, 1});
}

void VulkanBackend::object_motion(const ObjectMotionParams& p, const ObjectMotionOperands& o) {
  const uint32_t largest = validate_object_motion(p, o, this, "vulkan");
  const Tensor pieces = upload_pieces(p.pieces);
  OpBuffers buffers("object_motion");
  buffers.read(o.markers).read(o.touch_objects).read(&pieces).write(o.rotations).write(o.translations);
  const auto& pipeline =
      device_.pipelines().get(kernels::object_motion, buffers.interface<ObjectMotionPushConstants>(), {});
  const ObjectMotionPushConstants push{.marker_stride = p.marker_stride, .piece_base = 0};
  const auto piece_count = static_cast<uint32_t>(p.pieces.size());
  dispatch_items(buffers, pipeline, push, &ObjectMotionPushConstants::piece_base, piece_count, 1,
                 {ceil_div(largest, kObjectWorkgroup), 0, 1});
}

void VulkanBackend::object_placement(const ObjectPlacementParams& p, const ObjectPlacementOperands& o) {
  validate_object_placement(p, o, this, "vulkan");
  OpBuffers buffers("object_placement");
  buffers.read(o.sampler_out).read(o.initial).read_write(o.goal_input).read_write(o.bps_rotations);
  const auto& pipeline =
      device_.pipelines().get(kernels::object_placement, buffers.interface<ObjectPlacementPushConstants>(), {});
  const ObjectPlacementPushConstants push{.requests = p.requests,
                                          .sampler_row_stride = p.sampler_row_stride,
                                          .goal_row_stride = p.goal_row_stride,
                                          .goal_t_column = p.goal_t_column};
  dispatch(buffers, pipeline, push, {ceil_div(p.requests, kRequestWorkgroup), 1, 1});
}

void VulkanBackend::segment_keyframes(const SegmentKeyframesParams& p, const SegmentKeyframesOperands& o) {
  validate_segment_keyframes(p, o, this, "vulkan");
  OpBuffers buffers("segment_keyframes");
  buffers.read(o.goal_out)
      .read(o.start)
      .read(o.rest_joints)
      .write(o.x_h)
      .write(o.key_rotations)
      .write(o.key_translations)
      .write(o.frames);
  const auto& pipeline =
      device_.pipelines().get(kernels::segment_keyframes, buffers.interface<SegmentKeyframesPushConstants>(), {});
  const SegmentKeyframesPushConstants push{
      .requests = p.requests, .joints = p.joints, .goal_row_stride = p.goal_row_stride};
  dispatch(buffers, pipeline, push, {ceil_div(2ull * p.requests, kRequestWorkgroup), 1, 1});
}

void VulkanBackend::segment_to_canonical(const SegmentToCanonicalParams& p, const SegmentToCanonicalOperands& o) {
  const uint32_t largest = validate_segment_to_canonical(p, o, this, "vulkan");
  const Tensor pieces = upload_pieces(p.pieces);
  OpBuffers buffers("segment_to_canonical");
  buffers.read(o.frames).read(o.rest_joints).read(&pieces).read_write(o.rotations).read_write(o.translations);
  const auto& pipeline =
      device_.pipelines().get(kernels::segment_to_canonical, buffers.interface<SegmentToCanonicalPushConstants>(), {});
  const SegmentToCanonicalPushConstants push{.requests = p.requests, .joints = p.joints, .piece_base = 0};
  const auto piece_count = static_cast<uint32_t>(p.pieces.size());
  dispatch_items(buffers, pipeline, push, &SegmentToCanonicalPushConstants::piece_base, piece_count, 1,
                 {ceil_div(largest, kRequestWorkgroup), 0, 1});
}

void VulkanBackend::refine_pose(const RefinePoseParams& p, const RefinePoseOperands& o) {
  validate_refine_pose(p, o, this, "vulkan");
  static_assert(sizeof(RefinePiece) == 6 * sizeof(uint32_t));
  const Tensor pieces = upload_words({reinterpret_cast<const uint32_t*>(p.pieces.data()), 6 * p.pieces.size()});
  // A request without object points still binds a buffer there: the touch objects' (the kernel reads none).
  OpBuffers buffers("refine_pose");
  buffers.read(o.joints)
      .read(o.transforms)
      .read(o.markers)
      .read(o.contacts)
      .read(o.time)
      .read(o.touch_objects)
      .stand_in_for_absent()
      .read(o.sampler_out)
      .read_if(p.object_points > 0, o.object_points)
      .read(&pieces)
      .read_write(o.rotations)
      .read_write(o.translations)
      .read_write(o.plan)
      .write(o.summary);
  const auto& pipeline =
      device_.pipelines().get(kernels::refine_pose, buffers.interface<RefinePosePushConstants>(), {});
  const RefineRig& r = p.rig;
  const RefineSettings& s = p.settings;
  const RefinePosePushConstants push{.pieces_count = static_cast<uint32_t>(p.pieces.size()),
                                     .marker_stride = p.marker_stride,
                                     .object_points_count = p.object_points,
                                     .sampler_row_stride = p.sampler_row_stride,
                                     .flags = (s.feet ? 1u : 0u) | (s.hand ? 2u : 0u),
                                     .legs = pack_bytes(r.hip[0], r.knee[0], r.ankle[0], r.hip[1]),
                                     .legs_arm = pack_bytes(r.knee[1], r.ankle[1], r.arm_parent, r.shoulder),
                                     .arm_markers = pack_bytes(r.elbow, r.wrist, r.palm_marker, r.foot_marker_first),
                                     .contact_on = s.contact_on,
                                     .contact_off = s.contact_off,
                                     .plant_height_on = s.plant_height_on,
                                     .plant_height_off = s.plant_height_off,
                                     .plant_speed_on = s.plant_speed_on,
                                     .plant_speed_off = s.plant_speed_off,
                                     .blend_seconds = s.blend_seconds,
                                     .reach_seconds = s.reach_seconds,
                                     .max_reach = s.max_reach,
                                     .max_lean = s.max_lean};
  dispatch(buffers, pipeline, push, {ceil_div(static_cast<uint64_t>(p.pieces.size()), kRefineWorkgroup), 1, 1});
}

void VulkanBackend::attach_object(const AttachObjectParams& p, const AttachObjectOperands& o) {
  const uint32_t largest = validate_attach_object(p, o, this, "vulkan");
  const Tensor pieces = upload_pieces(p.pieces);
  OpBuffers buffers("attach_object");
  buffers.read(o.joints)
      .read(o.transforms)
      .read(o.touch_objects)
      .read(&pieces)
      .write(o.rotations)
      .write(o.translations);
  const auto& pipeline =
      device_.pipelines().get(kernels::attach_object, buffers.interface<AttachObjectPushConstants>(), {});
  const AttachObjectPushConstants push{.wrist = p.wrist, .piece_base = 0};
  const auto piece_count = static_cast<uint32_t>(p.pieces.size());
  dispatch_items(buffers, pipeline, push, &AttachObjectPushConstants::piece_base, piece_count, 1,
                 {ceil_div(largest, kRefineWorkgroup), 0, 1});
}

void VulkanBackend::finish() { stream_.submit_and_wait(); }

void VulkanBackend::flush() { stream_.submit(); }

}  // namespace runtime

std::unique_ptr<Backend> make_vulkan_backend(Context& context, const VulkanBackendOptions& options) {
  return std::make_unique<runtime::VulkanBackend>(context, options);
}

}  // namespace toho
