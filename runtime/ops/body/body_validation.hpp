#pragma once
// Checks shared by both backends before a body op runs: sizes, pieces inside the frame
// buffers, the parent list, operands present and made by this backend. Each throws
// toho::Error naming the op, the field or operand, and what was expected.
#include <string_view>

#include "toho/body_ops.hpp"

namespace toho::runtime {

void validate_rot6d(const Rot6dParams& params, const Rot6dOperands& operands, const void* backend,
                    std::string_view name);
// The two frame ops return the largest piece (rows), which sizes the dispatch grid.
uint32_t validate_forward_kinematics(const ForwardKinematicsParams& params, const ForwardKinematicsOperands& operands,
                                     const void* backend, std::string_view name);
uint32_t validate_skin(const SkinParams& params, const SkinOperands& operands, const void* backend,
                       std::string_view name);

}  // namespace toho::runtime
