// The embedded default model (include/toho/default_model.hpp). The symbols come from the
// translation unit cmake/EmbedFile.cmake generates: the file's bytes, by the assembler's .incbin.
#include "toho/default_model.hpp"

#include <cstdint>
#include <string>

extern "C" {
__attribute__((visibility("hidden"))) extern const std::byte toho_default_model_data[];
__attribute__((visibility("hidden"))) extern const uint64_t toho_default_model_size;
__attribute__((visibility("hidden"))) extern const char toho_default_model_name[];
}

namespace toho {

std::span<const std::byte> default_model_bytes() {
  return {toho_default_model_data, static_cast<size_t>(toho_default_model_size)};
}

std::string_view default_model_name() { return toho_default_model_name; }

Model load_default_model() {
  return load_model(default_model_bytes(), "the embedded default model (" + std::string(default_model_name()) + ")");
}

}  // namespace toho
