#pragma once
// Counter-based random numbers (Philox4x32-10, Salmon et al., SC'11): the n-th block of a
// stream is a pure function of (key, counter), so every request's latents are the same on
// every backend, in any batch, in any order (docs/MODEL.md, "The whole request").
#include <array>
#include <cstdint>
#include <span>

namespace toho {

using PhiloxCounter = std::array<uint32_t, 4>;
using PhiloxKey = std::array<uint32_t, 2>;

PhiloxCounter philox4x32_10(PhiloxCounter counter, PhiloxKey key);

// Which network a latent vector feeds: one stream per (seed, request, stage).
enum class LatentStage : uint32_t { object_sampler = 1, goal_touch = 2, goal_task = 3 };

// N(0, 1) samples (Box-Muller on pairs of 32-bit words) times `temperature`, for stream
// (seed, request, stage): key = seed, counter = (request low word, stage, block, request high word).
void standard_normals(uint64_t seed, uint64_t request, LatentStage stage, float temperature, std::span<float> out);

}  // namespace toho
