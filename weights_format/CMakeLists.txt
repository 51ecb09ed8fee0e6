# The toho-weights file (docs/WEIGHTS.md) and the .npy/.npz reader and writer.
toho_layer(toho_weights DEPENDS nlohmann_json::nlohmann_json PkgConfig::LIBZIP SOURCES
  dtype.cpp
  mapped_file.cpp
  safetensors_reader.cpp
  safetensors_writer.cpp
  manifest.cpp
  schema.cpp
  model_file.cpp
  init_weights.cpp
  model_fingerprint.cpp
  bounded_json.cpp
  file_sync.cpp
  default_model.cpp
  npy.cpp
  npz_reader.cpp
  npz_writer.cpp
)
