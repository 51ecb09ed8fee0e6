#include <cmath>
#include <set>

#include "toho/error.hpp"
#include "weights_format/model_layout.hpp"

namespace toho {
namespace weights {

std::string shape_text(const std::vector<uint64_t>& shape) {
  std::string text = "[";
  for (size_t i = 0; i < shape.size(); ++i) text += (i ? ", " : "") + std::to_string(shape[i]);
  return text + "]";
}

StorageType storage_type(DType dtype) {
  switch (dtype) {
    case DType::f32:
      return StorageType::f32;
    case DType::f16:
      return StorageType::f16;
    case DType::bf16:
      return StorageType::bf16;
  }
  return StorageType::f32;
}

DType file_dtype(StorageType storage) {
  switch (storage) {
    case StorageType::f32:
      return DType::f32;
    case StorageType::f16:
      return DType::f16;
    case StorageType::bf16:
      return DType::bf16;
  }
  return DType::f32;
}

ModelManifest check_model_layout(const SafetensorsLayout& layout, const std::string& source) {
  const auto manifest_text = layout.metadata.find(kManifestKey);
  if (manifest_text == layout.metadata.end()) {
    throw Error(source + ": no TOHO manifest (__metadata__ has no \"" + kManifestKey +
                "\" entry); is it a toho-weights file?");
  }
  ModelManifest manifest;
  try {
    manifest = ModelManifest::from_json(manifest_text->second);
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  const auto expected = expected_tensors(manifest);
  std::set<std::string> expected_names;
  for (const auto& spec : expected) expected_names.insert(spec.name);
  for (const auto& entry : layout.tensors) {
    if (!expected_names.count(entry.name)) {
      throw Error(source + ": unexpected tensor '" + entry.name + "' (not part of the model the manifest describes)");
    }
  }
  for (const auto& spec : expected) {
    const TensorEntry* found = nullptr;
    for (const auto& entry : layout.tensors) {
      if (entry.name == spec.name) found = &entry;
    }
    if (found == nullptr) {
      throw Error(source + ": missing tensor '" + spec.name + "' (expected shape " + shape_text(spec.shape) + ")");
    }
    if (found->shape != spec.shape) {
      throw Error(source + ": tensor '" + spec.name + "' has shape " + shape_text(found->shape) + ", expected " +
                  shape_text(spec.shape));
    }
  }
  return manifest;
}

}  // namespace weights

Model load_model(std::span<const std::byte> image, const std::string& source) {
  const weights::SafetensorsLayout layout = weights::parse_safetensors(image, source);
  Model model;
  model.manifest = weights::check_model_layout(layout, source);
  for (const auto& entry : layout.tensors) {
    HostTensor tensor;
    tensor.shape = entry.shape;
    tensor.stored_as = weights::storage_type(entry.dtype);
    tensor.values.resize(entry.elements());
    weights::decode_to_f32(entry.dtype, image.subspan(layout.data_offset + entry.begin, entry.end - entry.begin),
                           tensor.values);
    for (size_t i = 0; i < tensor.values.size(); ++i) {
      if (!std::isfinite(tensor.values[i])) {
        throw Error(source + ": tensor '" + entry.name + "' element " + std::to_string(i) + " is " +
                    (std::isnan(tensor.values[i]) ? "NaN" : "infinite") + "; every weight must be finite");
      }
    }
    model.tensors.emplace(entry.name, std::move(tensor));
  }
  return model;
}

Model load_model(const std::string& path) {
  const weights::MappedFile file(path);
  return load_model(file.bytes(), path);
}

void save_model(const Model& model, const std::string& path, StorageType storage) {
  const weights::DType dtype = weights::file_dtype(storage);
  std::vector<weights::TensorToWrite> tensors;
  for (const auto& spec : expected_tensors(model.manifest)) {
    const auto it = model.tensors.find(spec.name);
    if (it == model.tensors.end()) throw Error("save_model " + path + ": missing tensor '" + spec.name + "'");
    uint64_t elements = 1;
    for (uint64_t d : spec.shape) elements *= d;
    if (it->second.shape != spec.shape || it->second.values.size() != elements) {
      throw Error("save_model " + path + ": tensor '" + spec.name + "' does not have shape " +
                  weights::shape_text(spec.shape));
    }
    weights::TensorToWrite t{spec.name, dtype, spec.shape,
                             std::vector<std::byte>(elements * weights::dtype_size(dtype))};
    weights::encode_from_f32(dtype, it->second.values, t.bytes);
    tensors.push_back(std::move(t));
  }
  if (tensors.size() != model.tensors.size()) {
    throw Error("save_model " + path + ": the model holds tensors its manifest does not describe");
  }
  const auto image = weights::serialize_safetensors(tensors, {{weights::kManifestKey, model.manifest.to_json()}});
  weights::write_file_atomically(path, image);
}

}  // namespace toho
