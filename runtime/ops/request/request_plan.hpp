#pragma once
// How the Vulkan backend dispatches the runtime's glue ops: push constants, mirroring the kernels.
#include <cstdint>

namespace toho::runtime {

struct ObjectPlacementPushConstants {  // kernels/object/object_placement.comp
  uint32_t requests, sampler_row_stride, goal_row_stride, goal_t_column;
};
static_assert(sizeof(ObjectPlacementPushConstants) == 16);

struct SegmentKeyframesPushConstants {  // kernels/request/segment_keyframes.comp
  uint32_t requests, joints, goal_row_stride;
};
static_assert(sizeof(SegmentKeyframesPushConstants) == 12);

struct SegmentToCanonicalPushConstants {  // kernels/request/segment_to_canonical.comp
  uint32_t requests, joints, piece_base;
};
static_assert(sizeof(SegmentToCanonicalPushConstants) == 12);

constexpr uint32_t kRequestWorkgroup = 64;  // local_size_x of the three glue kernels

}  // namespace toho::runtime
