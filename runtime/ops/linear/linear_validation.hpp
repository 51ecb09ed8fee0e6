#pragma once
// Checks shared by both backends before a linear op runs: operands present, made by this
// backend, large enough for the layout, and not aliased where the kernel cannot allow it.
#include <string_view>

#include "toho/backend.hpp"

namespace toho::runtime {

// A batch that shares its weights and bias is one GEMM over batch * rows rows: item strides
// are rows * row_stride, so the memory is the same. Returns `params` unchanged otherwise.
LinearParams fold_shared_weight_batch(const LinearParams& params);

void validate_linear_operands(const LinearParams& params, const LinearLayout& layout, const LinearOperands& operands,
                              const void* backend_identity, std::string_view backend_name);

}  // namespace toho::runtime
