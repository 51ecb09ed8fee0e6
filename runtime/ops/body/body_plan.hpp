#pragma once
// How the Vulkan backend dispatches the body ops: push constants, mirroring the kernels' blocks.
#include <cstdint>

namespace toho::runtime {

struct Rot6dPushConstants {  // kernels/body/rot6d_to_matrix.comp
  uint32_t count, base;
};
static_assert(sizeof(Rot6dPushConstants) == 8);

struct ForwardKinematicsPushConstants {  // kernels/body/forward_kinematics.comp
  uint32_t piece_base, write_pose_features;
};
static_assert(sizeof(ForwardKinematicsPushConstants) == 8);

struct SkinPushConstants {  // kernels/body/skin_vertices.comp
  uint32_t vertices, influences, has_pose_offsets, piece_base;
};
static_assert(sizeof(SkinPushConstants) == 16);

constexpr uint32_t kBodyWorkgroup = 64;  // local_size_x of the three body kernels

}  // namespace toho::runtime
