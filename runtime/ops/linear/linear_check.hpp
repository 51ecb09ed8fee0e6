#pragma once
// Running one linear op end to end on any backend and comparing two results: shared by the
// self-test, the parity tests and the benchmarks.
#include <cstdint>
#include <span>
#include <vector>

#include "toho/backend.hpp"

namespace toho::runtime {

struct LinearInputs {
  std::vector<float> x, weight, bias, residual;  // sized by the layout; padding holds garbage
};

// Uniform in [-1, 1) from a fixed seed; row padding gets large values (1e6), so a kernel that
// reads past in_features shows up as a wrong result.
LinearInputs random_linear_inputs(const LinearParams& params, uint32_t seed);

// Uploads `inputs`, runs the op and returns the whole y tensor (padding included). With
// `residual_in_y`, y starts as the residual and is passed as the residual operand too.
std::vector<float> run_linear(Backend& backend, const LinearParams& params, const LinearInputs& inputs,
                              bool residual_in_y = false);

// The largest error of `got` against `want`: for each output, |got - want| divided by the
// magnitude of the terms summed into it (sum_k |x_k w_k| + |bias| + |residual|; activations
// are 1-Lipschitz, so this bounds their error too). Padding between rows must be untouched:
// there any difference counts in full.
double linear_parity_error(const LinearParams& params, const LinearInputs& inputs, std::span<const float> got,
                           std::span<const float> want);

}  // namespace toho::runtime
