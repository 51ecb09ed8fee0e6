#pragma once
// Checks shared by both backends before a stage 5 op runs; each throws toho::Error naming the
// op, the field or operand, and what was expected.
#include <string_view>

#include "toho/refine_ops.hpp"

namespace toho::runtime {

void validate_refine_pose(const RefinePoseParams& params, const RefinePoseOperands& operands, const void* backend,
                          std::string_view name);
// Returns the largest piece (rows), which sizes the dispatch grid.
uint32_t validate_attach_object(const AttachObjectParams& params, const AttachObjectOperands& operands,
                                const void* backend, std::string_view name);

}  // namespace toho::runtime
