#pragma once
// The device's peak fp32 FMA rate, measured with kernels/linear/fma_peak_probe.comp.
#include "toho/context.hpp"

namespace toho::bench {

struct PeakProbe {
  double gflops = 0.0;
  double seconds = 0.0;
};

PeakProbe measure_fma_peak(Context& context, int repeats);

}  // namespace toho::bench
