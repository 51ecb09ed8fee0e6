#pragma once
// Checks shared by both backends before an inbetweener op runs: sizes, strides, pieces inside
// the frame buffers, operands present and made by this backend. Each throws toho::Error
// naming the op, the field or operand, and what was expected.
#include <cstdint>
#include <span>
#include <string_view>

#include "runtime/ops/op_checks.hpp"
#include "toho/inr_ops.hpp"

namespace toho::runtime {

void validate_fmm(const FmmParams& params, const FmmOperands& operands, const void* backend, std::string_view name);
// Returns the largest piece (rows), which sizes the dispatch grid.
uint32_t validate_inr_layer(const InrLayerParams& params, const InrLayerOperands& operands, const void* backend,
                            std::string_view name);
uint32_t validate_inr_output(const InrOutputParams& params, const InrOutputOperands& operands, const void* backend,
                             std::string_view name);

}  // namespace toho::runtime
