// model_fingerprint: FNV-1a over what decides a model's outputs, so that a motion file can say
// which model made it and `toho upsample` can refuse another one.
#include <bit>
#include <cstdio>
#include <string>

#include "toho/model.hpp"

namespace toho {
namespace {

struct Fnv1a {
  uint64_t hash = 0xcbf29ce484222325ull;
  void bytes(const void* data, size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) hash = (hash ^ p[i]) * 0x100000001b3ull;
  }
  void text(const std::string& s) { bytes(s.data(), s.size() + 1); }  // the NUL separates fields
};

}  // namespace

std::string model_fingerprint(const Model& model) {
  Fnv1a f;
  f.text(model.manifest.to_json());
  for (const auto& [name, tensor] : model.tensors) {  // std::map: name order
    f.text(name);
    f.bytes(tensor.shape.data(), tensor.shape.size() * sizeof(uint64_t));
    // The fp32 values as loaded: the same file gives the same fingerprint whatever its dtype.
    f.bytes(tensor.values.data(), tensor.values.size() * sizeof(float));
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(f.hash));
  return hex;
}

}  // namespace toho
