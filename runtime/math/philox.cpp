#include "toho/philox.hpp"

#include <cmath>

namespace toho {
namespace {

constexpr uint32_t kMultiplier0 = 0xD2511F53u, kMultiplier1 = 0xCD9E8D57u;
constexpr uint32_t kWeyl0 = 0x9E3779B9u, kWeyl1 = 0xBB67AE85u;

void multiply_hi_lo(uint32_t a, uint32_t b, uint32_t& hi, uint32_t& lo) {
  const uint64_t product = uint64_t{a} * b;
  hi = static_cast<uint32_t>(product >> 32);
  lo = static_cast<uint32_t>(product);
}

}  // namespace

PhiloxCounter philox4x32_10(PhiloxCounter x, PhiloxKey key) {
  for (int round = 0; round < 10; ++round) {
    uint32_t hi0, lo0, hi1, lo1;
    multiply_hi_lo(kMultiplier0, x[0], hi0, lo0);
    multiply_hi_lo(kMultiplier1, x[2], hi1, lo1);
    x = {hi1 ^ x[1] ^ key[0], lo1, hi0 ^ x[3] ^ key[1], lo0};
    key[0] += kWeyl0;
    key[1] += kWeyl1;
  }
  return x;
}

void standard_normals(uint64_t seed, uint64_t request, LatentStage stage, float temperature, std::span<float> out) {
  const PhiloxKey key = {static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32)};
  constexpr double kTwoPi = 6.283185307179586;
  // 2^-32 scaled words in (0, 1]: the log never sees 0.
  auto unit = [](uint32_t word) { return (static_cast<double>(word) + 1.0) * 0x1.0p-32; };
  for (size_t i = 0; i < out.size(); i += 4) {
    const PhiloxCounter block = philox4x32_10({static_cast<uint32_t>(request), static_cast<uint32_t>(stage),
                                               static_cast<uint32_t>(i / 4), static_cast<uint32_t>(request >> 32)},
                                              key);
    for (size_t pair = 0; pair < 2; ++pair) {
      const double radius = std::sqrt(-2.0 * std::log(unit(block[2 * pair])));
      const double angle = kTwoPi * unit(block[2 * pair + 1]);
      const double normals[2] = {radius * std::cos(angle), radius * std::sin(angle)};
      for (size_t k = 0; k < 2 && i + 2 * pair + k < out.size(); ++k) {
        out[i + 2 * pair + k] = static_cast<float>(normals[k] * temperature);
      }
    }
  }
}

}  // namespace toho
