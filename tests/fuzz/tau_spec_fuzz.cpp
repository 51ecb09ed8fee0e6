// libFuzzer target for the τ spec parser (include/toho/tau_schedule.hpp, parse_tau_spec): any
// text must give a valid schedule of at most max_tau_frames values or raise one toho::Error; a
// crash, a sanitizer report, another exception (std::stod's, say), a hang, a schedule that
// validate_tau refuses or one over the frame limit is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "toho/error.hpp"
#include "toho/tau_schedule.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view spec(reinterpret_cast<const char*>(data), size);
  std::vector<float> tau;
  try {
    tau = toho::parse_tau_spec(spec);
  } catch (const toho::Error&) {
    return 0;
  }
  if (tau.size() > toho::max_tau_frames) {
    std::fprintf(stderr, "parse_tau_spec gave %zu frames, over max_tau_frames\n", tau.size());
    std::abort();
  }
  toho::validate_tau(tau, "fuzz tau");  // throws (uncaught: a finding) for an empty or out-of-range schedule
  return 0;
}
