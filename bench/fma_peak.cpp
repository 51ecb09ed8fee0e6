#include "bench/fma_peak.hpp"

#include <algorithm>
#include <chrono>

#include "engine/command_stream.hpp"
#include "engine/device.hpp"
#include "toho_kernels/shaders.hpp"

namespace toho::bench {

PeakProbe measure_fma_peak(Context& context, int repeats) {
  constexpr uint32_t kWorkgroup = 64;
  constexpr uint32_t kChains = 8;
  engine::Device& device = engine::device_of(context);
  // Enough invocations to fill every core's SIMD lanes many times over.
  struct Push {
    uint32_t iterations, invocations;
  } push{4096, kWorkgroup * 512};
  const auto& pipeline =
      device.pipelines().get(kernels::fma_peak_probe, {1, sizeof(Push)}, {{{0, kWorkgroup}, {1, kChains}}});
  const auto sink = device.tensor_arena()->allocate(uint64_t{push.invocations} * 16);
  engine::CommandStream stream(device);
  const engine::BufferBinding binding{sink, true};
  const std::span<const std::byte> push_bytes(reinterpret_cast<const std::byte*>(&push), sizeof(push));
  PeakProbe best;
  for (int r = 0; r < repeats + 1; ++r) {  // the first run compiles and warms up
    const auto start = std::chrono::steady_clock::now();
    stream.dispatch(pipeline, {&binding, 1}, push_bytes, {push.invocations / kWorkgroup, 1, 1});
    stream.submit_and_wait();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double gflops = static_cast<double>(push.invocations) * push.iterations * kChains * 4 * 2 / seconds * 1e-9;
    if (r > 0 && gflops > best.gflops) best = {gflops, seconds};
  }
  device.tensor_arena()->release(sink);
  return best;
}

}  // namespace toho::bench
