// libFuzzer target for the weights parser and the schema check: any input must either parse
// or raise one toho::Error; a crash, a sanitizer report or any other exception is a finding.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "toho/error.hpp"
#include "weights_format/model_layout.hpp"
#include "weights_format/safetensors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> file(reinterpret_cast<const std::byte*>(data), size);
  try {
    const auto layout = toho::weights::parse_safetensors(file, "fuzz input");
    // Touch every tensor byte the layout promises, as the loader does.
    for (const auto& entry : layout.tensors) {
      if (entry.elements() > (1u << 20)) continue;
      std::vector<float> values(entry.elements());
      toho::weights::decode_to_f32(entry.dtype, file.subspan(layout.data_offset + entry.begin, entry.end - entry.begin),
                                   values);
    }
    toho::weights::check_model_layout(layout, "fuzz input");
  } catch (const toho::Error&) {
  }
  return 0;
}
