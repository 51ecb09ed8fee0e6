#pragma once
// A TOHO model: its manifest (every hyperparameter of docs/MODEL.md) and its weights,
// read from and written to one toho-weights file (docs/WEIGHTS.md).
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "toho/model_envelope.hpp"

namespace toho {

struct ModelManifest {
  std::string format = "toho-weights";
  uint32_t version = 1;
  std::string provenance;
  std::vector<std::string> tasks;
  std::vector<std::string> goal_tasks;  // "touch" + tasks
  uint32_t joints = 55;
  uint32_t betas = 10;
  uint32_t object_latent = 16, object_hidden = 256;
  uint32_t goal_latent = 16, goal_hidden = 256, rh2obj_points = 99;
  uint32_t bps_points = 1024;
  double bps_radius = 0.15;
  uint32_t hyper_hidden = 512, hyper_res_blocks = 2;
  uint32_t inr_layers = 4, inr_width = 256, fmm_rank = 8, time_frequencies = 8;
  bool contact_head = false;
  uint32_t contact_markers = 8;
  double blend_tau = 5.0 / 63.0;
  // Optional: what the training data covered (include/toho/model_envelope.hpp); none for
  // models written before it existed.
  std::optional<ModelEnvelope> envelope;

  // Derived sizes (docs/WEIGHTS.md, "Tensors").
  uint32_t pose_size() const { return 6 * joints; }
  uint32_t object_sampler_input() const;
  uint32_t goal_net_input() const;
  uint32_t inbetween_input() const { return 2 * pose_size() + 3; }
  uint32_t time_embedding_size() const { return 1 + 2 * time_frequencies; }
  uint32_t inr_output() const { return pose_size() + 3 + (contact_head ? contact_markers : 0); }
  uint64_t connector_size() const;

  // Parses and validates; throws toho::Error naming the key ("manifest: inbetween.width ...").
  static ModelManifest from_json(std::string_view text);
  std::string to_json() const;
};

// "paper" (docs/MODEL.md defaults) or "demo" (smaller); throws toho::Error for another name.
ModelManifest manifest_preset(std::string_view name);

struct TensorSpec {
  std::string name;
  std::vector<uint64_t> shape;
};
// Every tensor the networks need, in name order.
std::vector<TensorSpec> expected_tensors(const ModelManifest& manifest);
// The network a tensor belongs to: "object_sampler", "goal_net", "bps" or "inbetween".
std::string network_of(const std::string& tensor_name);

enum class StorageType { f32, f16, bf16 };

struct HostTensor {
  std::vector<uint64_t> shape;
  std::vector<float> values;
  StorageType stored_as = StorageType::f32;  // the dtype in the file it came from
};

struct Model {
  ModelManifest manifest;
  std::map<std::string, HostTensor> tensors;
};

// Reads, validates (container, manifest, schema, finite values) and converts to fp32. Every
// problem is one toho::Error naming the file and the tensor or key.
Model load_model(const std::string& path);
// The same from a whole file image in memory (the checks are those of load_model(path));
// `source` names the image in errors, e.g. "the embedded default model".
Model load_model(std::span<const std::byte> image, const std::string& source);
// Writes every tensor as `storage`, atomically. The tensors must match the manifest's schema.
void save_model(const Model& model, const std::string& path, StorageType storage = StorageType::f32);
// Seeded random weights with PyTorch's default init (Linear: U(-1/sqrt(in), 1/sqrt(in)) for
// weight and bias), norms mean 0 / std 1, alpha 0.1, BPS basis uniform in its ball. The same
// seed gives the same bits on every machine.
Model init_model(const ModelManifest& manifest, uint64_t seed);

// 16 hex digits identifying the manifest and every tensor's fp32 values (FNV-1a 64): a motion
// export records it, so a file can be matched to the model that made it. Not a security hash.
std::string model_fingerprint(const Model& model);

struct NetworkSize {
  std::string network;
  uint64_t tensors = 0;
  uint64_t parameters = 0;
};
std::vector<NetworkSize> network_sizes(const ModelManifest& manifest);

}  // namespace toho
