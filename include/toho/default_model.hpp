#pragma once
// The default model, compiled into the library: the bytes of the toho-weights file
// models/toho-demo-procedural.safetensors (the demo preset trained on the procedural data
// set, docs/TRAINING.md) as they were at build time, so `toho generate` needs no file on disk.
// CMake embeds the file with cmake/EmbedFile.cmake (TOHO_DEFAULT_MODEL names another one) and
// rebuilds when it changes.
#include <cstddef>
#include <span>
#include <string_view>

#include "toho/model.hpp"

namespace toho {

// The embedded file, byte for byte.
std::span<const std::byte> default_model_bytes();
// Its file name without the directory, e.g. "toho-demo-procedural.safetensors".
std::string_view default_model_name();
// load_model on those bytes, with every check of load_model(path); an error names "the
// embedded default model (NAME)".
Model load_default_model();

}  // namespace toho
