#pragma once
// The linear kernel run on a device and checked against the cpu backend, over a few shapes
// that cover both weight modes, residuals, activations and ragged edges. Used by
// `toho selftest` and the README's run command.
#include <string>
#include <vector>

#include "toho/backend.hpp"

namespace toho {

struct SelfTestCase {
  std::string description;
  double max_error = 0.0;  // the parity metric of tests/linear_parity_test.cpp
  bool passed = false;
};

struct SelfTestReport {
  std::string device;
  std::string variant;
  std::vector<SelfTestCase> cases;
  bool passed() const;
};

SelfTestReport run_linear_self_test(Context& context, LinearVariant variant = LinearVariant::automatic);

}  // namespace toho
