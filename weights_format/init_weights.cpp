// Seeded random weights for smoke tests and benchmarks (toho init-weights).
#include <cmath>

#include "toho/error.hpp"
#include "toho/model.hpp"

namespace toho {
namespace {

// SplitMix64: tiny, fast, and the same sequence on every platform (std distributions are not).
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  // Uniform in [lo, hi), from the top 24 bits (exactly representable in fp32).
  float uniform(float lo, float hi) { return lo + (hi - lo) * static_cast<float>(next() >> 40) * 0x1.0p-24f; }

 private:
  uint64_t state_;
};

uint64_t fnv1a(const std::string& text) {
  uint64_t hash = 0xcbf29ce484222325ull;
  for (unsigned char c : text) hash = (hash ^ c) * 0x100000001b3ull;
  return hash;
}

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

Model init_model(const ModelManifest& manifest, uint64_t seed) {
  Model model;
  model.manifest = manifest;
  const auto specs = expected_tensors(manifest);
  // A bias takes its bound from its weight's fan-in (PyTorch's nn.Linear.reset_parameters).
  std::map<std::string, uint64_t> fan_in;
  for (const auto& spec : specs) {
    if (ends_with(spec.name, ".weight") || ends_with(spec.name, ".weight_shared")) {
      fan_in[spec.name.substr(0, spec.name.rfind('.'))] = spec.shape[1];
    }
  }
  for (const auto& spec : specs) {
    HostTensor tensor;
    tensor.shape = spec.shape;
    uint64_t elements = 1;
    for (uint64_t d : spec.shape) elements *= d;
    tensor.values.resize(elements);
    // One stream per tensor, keyed by its name: adding a tensor changes no other.
    SplitMix64 rng(seed ^ fnv1a(spec.name));
    const std::string layer = spec.name.substr(0, spec.name.rfind('.'));
    if (ends_with(spec.name, ".norm.mean")) {
      std::fill(tensor.values.begin(), tensor.values.end(), 0.0f);
    } else if (ends_with(spec.name, ".norm.std")) {
      std::fill(tensor.values.begin(), tensor.values.end(), 1.0f);
    } else if (ends_with(spec.name, ".alpha")) {
      std::fill(tensor.values.begin(), tensor.values.end(), 0.1f);
    } else if (spec.name == "bps.basis") {
      const auto r = static_cast<float>(manifest.bps_radius);
      for (uint64_t p = 0; p < spec.shape[0]; ++p) {
        float x, y, z;
        do {  // rejection sampling from the cube: uniform in the ball
          x = rng.uniform(-1, 1), y = rng.uniform(-1, 1), z = rng.uniform(-1, 1);
        } while (x * x + y * y + z * z > 1.0f);
        tensor.values[3 * p] = r * x, tensor.values[3 * p + 1] = r * y, tensor.values[3 * p + 2] = r * z;
      }
    } else if (fan_in.count(layer)) {
      const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in.at(layer)));
      for (float& v : tensor.values) v = rng.uniform(-bound, bound);
    } else {
      throw Error("init_model: no init rule for tensor '" + spec.name + "'");
    }
    model.tensors.emplace(spec.name, std::move(tensor));
  }
  return model;
}

}  // namespace toho
