#pragma once
// How the Vulkan backend dispatches the stage 5 ops: push constants, mirroring the kernels' blocks.
#include <cstdint>

namespace toho::runtime {

struct RefinePosePushConstants {  // kernels/refine/refine_pose.comp
  uint32_t pieces_count, marker_stride, object_points_count, sampler_row_stride, flags;
  uint32_t legs, legs_arm, arm_markers;  // joint and marker ids, a byte each
  float contact_on, contact_off, plant_height_on, plant_height_off, plant_speed_on, plant_speed_off;
  float blend_seconds, reach_seconds, max_reach, max_lean;
};
static_assert(sizeof(RefinePosePushConstants) == 72);

struct AttachObjectPushConstants {  // kernels/refine/attach_object.comp
  uint32_t wrist, piece_base;
};
static_assert(sizeof(AttachObjectPushConstants) == 8);

constexpr uint32_t kRefineWorkgroup = 64;  // local_size_x of both stage 5 kernels

// Four ids of at most 255 in one word, the first in the lowest byte.
constexpr uint32_t pack_bytes(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  return a | (b << 8) | (c << 16) | (d << 24);
}

}  // namespace toho::runtime
