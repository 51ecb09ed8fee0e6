#pragma once
// How the Vulkan backend dispatches the object ops: push constants, mirroring the kernels' blocks.
#include <cstdint>

namespace toho::runtime {

struct BpsPushConstants {  // kernels/object/bps_encode.comp
  uint32_t points, basis_points, out_row_stride, out_column, request_base;
};
static_assert(sizeof(BpsPushConstants) == 20);

struct ObjectMotionPushConstants {  // kernels/object/object_motion.comp
  uint32_t marker_stride, piece_base;
};
static_assert(sizeof(ObjectMotionPushConstants) == 8);

constexpr uint32_t kObjectWorkgroup = 64;  // local_size_x of both object kernels

}  // namespace toho::runtime
