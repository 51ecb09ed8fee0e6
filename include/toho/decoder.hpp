#pragma once
// Stages 1 and 2 of TOHO (docs/MODEL.md, "Building blocks" to "Stage 2"): the object-parameters sampler and the goal
// net are both a GOAL-style cVAE decoder D, made resident on one backend and run on its linear
// op; and the host-side builders of their raw inputs, in docs/MODEL.md's concatenation order.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "toho/backend.hpp"
#include "toho/model.hpp"

namespace toho {

// D(input): x0 = Norm(input); x = rb1(x0); x = rb2(concat[x0, x]); x = rb3(x); heads on x.
class CvaeDecoder {
 public:
  // One head's columns in the output: [offset, offset + size).
  struct Head {
    std::string name;
    uint32_t offset = 0, size = 0;
  };

  // Uploads the network `prefix` ("object_sampler" or "goal_net") of `model` once, its input
  // Norm folded into every linear that reads x0, so the device reads the raw input. Throws
  // toho::Error naming a missing or mis-shaped tensor. The backend must outlive the decoder.
  CvaeDecoder(Backend& backend, const Model& model, std::string_view prefix);

  const std::string& prefix() const { return prefix_; }
  uint32_t input_size() const { return input_size_; }
  uint32_t hidden_size() const { return hidden_size_; }
  // Every head, side by side in docs/MODEL.md order.
  uint32_t output_size() const { return output_size_; }
  const std::vector<Head>& heads() const { return heads_; }
  // Throws toho::Error for a name the network does not have.
  const Head& head(std::string_view name) const;

  // x: rows x input_size raw inputs (as the builders below make them, before the Norm).
  // Returns rows x output_size. Recorded on the backend, nothing is read back.
  Tensor forward(const Tensor& x, uint32_t rows) const;

 private:
  // One linear op's weights on the backend; `bias` is invalid for a linear without one.
  struct Layer {
    Tensor weight, bias;
    uint32_t in = 0, out = 0;
  };
  void record(const Layer& layer, const Tensor& x, uint32_t rows, Activation activation, const Tensor* residual,
              Tensor& y) const;

  Backend& backend_;
  std::string prefix_;
  uint32_t input_size_ = 0, hidden_size_ = 0, output_size_ = 0;
  std::vector<Head> heads_;
  // rb1: fc1 and the shortcut read x0 (Norm folded in). The shortcut is LReLU(fc3(x0)), or,
  // when input_size == hidden_size (no fc3), x0 itself: the Norm as a diagonal linear.
  Layer rb1_fc1_, rb1_shortcut_, rb1_fc2_;
  bool rb1_shortcut_is_fc3_ = true;
  // rb2 on concat[x0, x]: each of fc1 and fc3 split into its x0 columns (Norm folded, no bias)
  // and its x columns (with the bias), so the concatenation is never built.
  Layer rb2_fc1_x0_, rb2_fc1_x_, rb2_fc3_x0_, rb2_fc3_x_, rb2_fc2_;
  Layer rb3_fc1_, rb3_fc2_;
  Layer heads_layer_;  // every head's weight rows stacked: output_size x hidden_size
};

// The parts of the object sampler's input (docs/MODEL.md, "Stage 1"), each `rows` x its size,
// row-major; the members are in concatenation order.
struct ObjectSamplerInputParts {
  std::span<const float> z;            // object_latent
  std::span<const float> task_onehot;  // tasks.size()
  std::span<const float> betas;        // betas
  std::span<const float> t_o_init;     // 3
  std::span<const float> r_o_init;     // 6: 6D, rows convention
};
// [z, onehot(task), β, t_o_init, r_o_init]: rows x manifest.object_sampler_input().
std::vector<float> object_sampler_input(const ModelManifest& manifest, uint32_t rows,
                                        const ObjectSamplerInputParts& parts);

// The parts of the goal net's input (docs/MODEL.md, "Stage 2"), as above.
struct GoalNetInputParts {
  std::span<const float> betas;        // betas
  std::span<const float> t_o;          // 3
  std::span<const float> bps;          // bps_points
  std::span<const float> goal_onehot;  // goal_tasks.size()
  std::span<const float> z;            // goal_latent
};
// [β, t_o, bps, onehot(goal_task), z]: rows x manifest.goal_net_input().
std::vector<float> goal_net_input(const ModelManifest& manifest, uint32_t rows, const GoalNetInputParts& parts);

// The one-hot vector of `name` over `names` (manifest.tasks or manifest.goal_tasks).
std::vector<float> one_hot(std::span<const std::string> names, std::string_view name);

}  // namespace toho
