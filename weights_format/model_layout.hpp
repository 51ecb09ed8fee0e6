#pragma once
// The checks between a parsed safetensors layout and a model: the manifest in __metadata__ and
// the exact tensor set it implies. Separate from file I/O so that the fuzzer can drive it.
#include <string>

#include "toho/model.hpp"
#include "weights_format/safetensors.hpp"

namespace toho::weights {

constexpr const char* kManifestKey = "toho";

// Reads and validates the manifest, then checks that the layout holds exactly the expected
// tensors with the expected shapes. Throws toho::Error naming `source` and the tensor or key.
ModelManifest check_model_layout(const SafetensorsLayout& layout, const std::string& source);

StorageType storage_type(DType dtype);
std::string shape_text(const std::vector<uint64_t>& shape);  // "[256, 663]"
DType file_dtype(StorageType storage);

}  // namespace toho::weights
