#pragma once
// Checks shared by both backends before an object op runs; each throws toho::Error naming
// the op, the field or operand, and what was expected.
#include <string_view>

#include "toho/object_ops.hpp"

namespace toho::runtime {

// The per-frame object pose outputs of object_motion and attach_object: touch_objects
// (sequences x 12) in, rotations (rows x 9) and translations (rows x 3) out, two tensors.
void check_object_pose_operands(std::string_view op, const Tensor* touch_objects, const Tensor* rotations,
                                const Tensor* translations, uint32_t rows, uint32_t sequences, const void* backend,
                                std::string_view name);

void validate_bps(const BpsParams& params, const BpsOperands& operands, const void* backend, std::string_view name);
// Returns the largest piece (rows), which sizes the dispatch grid.
uint32_t validate_object_motion(const ObjectMotionParams& params, const ObjectMotionOperands& operands,
                                const void* backend, std::string_view name);

}  // namespace toho::runtime
