#pragma once
// Checks shared by both backends before a glue op of the runtime runs; each throws
// toho::Error naming the op, the field or operand, and what was expected.
#include <string_view>

#include "toho/request_ops.hpp"

namespace toho::runtime {

void validate_object_placement(const ObjectPlacementParams& params, const ObjectPlacementOperands& operands,
                               const void* backend, std::string_view name);
void validate_segment_keyframes(const SegmentKeyframesParams& params, const SegmentKeyframesOperands& operands,
                                const void* backend, std::string_view name);
// Returns the largest piece (rows).
uint32_t validate_segment_to_canonical(const SegmentToCanonicalParams& params,
                                       const SegmentToCanonicalOperands& operands, const void* backend,
                                       std::string_view name);

}  // namespace toho::runtime
