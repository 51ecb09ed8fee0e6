#pragma once
// The Vulkan backend: tensors are arena slices, ops are dispatches recorded into one command
// stream, submitted when the host reads a tensor or calls finish().
#include <memory>

#include "engine/command_stream.hpp"
#include "engine/device.hpp"
#include "runtime/ops/linear/linear_plan.hpp"
#include "toho/backend.hpp"

namespace toho::runtime {

class OpBuffers;

class VulkanBackend final : public Backend {
 public:
  VulkanBackend(Context& context, const VulkanBackendOptions& options, const LinearTiling& tiling = {});

  BackendKind kind() const override { return BackendKind::vulkan; }
  std::string name() const override;
  Tensor create_tensor(size_t elements) override;
  void write(const Tensor& tensor, std::span<const float> data) override;
  void read(const Tensor& tensor, std::span<float> data) override;
  void linear(const LinearParams& params, const LinearOperands& operands) override;
  void fmm_synthesize(const FmmParams& params, const FmmOperands& operands) override;
  void inr_layer(const InrLayerParams& params, const InrLayerOperands& operands) override;
  void inr_output(const InrOutputParams& params, const InrOutputOperands& operands) override;
  void rot6d_to_matrix(const Rot6dParams& params, const Rot6dOperands& operands) override;
  void forward_kinematics(const ForwardKinematicsParams& params, const ForwardKinematicsOperands& operands) override;
  void skin(const SkinParams& params, const SkinOperands& operands) override;
  void bps_encode(const BpsParams& params, const BpsOperands& operands) override;
  void object_motion(const ObjectMotionParams& params, const ObjectMotionOperands& operands) override;
  void object_placement(const ObjectPlacementParams& params, const ObjectPlacementOperands& operands) override;
  void segment_keyframes(const SegmentKeyframesParams& params, const SegmentKeyframesOperands& operands) override;
  void refine_pose(const RefinePoseParams& params, const RefinePoseOperands& operands) override;
  void attach_object(const AttachObjectParams& params, const AttachObjectOperands& operands) override;
  void segment_to_canonical(const SegmentToCanonicalParams& params,
                            const SegmentToCanonicalOperands& operands) override;
  void finish() override;
  void flush() override;
  uint64_t max_op_tensor_bytes() const override { return device_.caps().max_storage_buffer_range; }

  // For tests and benchmarks: what the stream recorded and how a linear op would run.
  const engine::CommandStream& stream() const { return stream_; }
  LinearPlan plan(const LinearParams& params) const;

 private:
  // The pieces as a device tensor of (sequence, first row, rows) words, kept alive by the stream.
  Tensor upload_pieces(std::span<const FramePiece> pieces);
  // Any words (uint32, int32) as a device tensor, bit for bit, kept alive by the stream.
  Tensor upload_words(std::span<const uint32_t> words);
  // Records one dispatch of `groups` workgroups on `buffers` (checked against `pipeline`) and
  // keeps their tensors alive.
  template <typename Push>
  void dispatch(const OpBuffers& buffers, const engine::ComputePipeline& pipeline, const Push& push,
                std::array<uint32_t, 3> groups);
  // The same for a grid whose `axis` counts `items` (pieces, sequences, requests, batch items):
  // as many dispatches as the device's workgroup-count limit on that axis needs, each with its
  // first item times `base_per_item` in the push constants' `base` member (a kernel that counts
  // invocations there gets its workgroup size). `groups` gives the other two axes.
  template <typename Push>
  void dispatch_items(const OpBuffers& buffers, const engine::ComputePipeline& pipeline, Push push,
                      uint32_t Push::*base, uint32_t items, int axis, std::array<uint32_t, 3> groups,
                      uint32_t base_per_item = 1);

  engine::Device& device_;
  VulkanBackendOptions options_;
  LinearTiling tiling_;
  engine::CommandStream stream_;
};

}  // namespace toho::runtime
