// The tensor names and shapes a manifest implies (docs/WEIGHTS.md, "Tensors").
#include <algorithm>

#include "toho/model.hpp"

namespace toho {
namespace {

using Shape = std::vector<uint64_t>;

void linear(std::vector<TensorSpec>& out, const std::string& name, uint64_t in, uint64_t out_features) {
  out.push_back({name + ".weight", {out_features, in}});
  out.push_back({name + ".bias", {out_features}});
}

void res_block(std::vector<TensorSpec>& out, const std::string& name, uint64_t in, uint64_t hidden) {
  linear(out, name + ".fc1", in, hidden);
  linear(out, name + ".fc2", hidden, hidden);
  if (in != hidden) linear(out, name + ".fc3", in, hidden);
}

void decoder(std::vector<TensorSpec>& out, const std::string& prefix, uint64_t in, uint64_t hidden) {
  out.push_back({prefix + ".norm.mean", {in}});
  out.push_back({prefix + ".norm.std", {in}});
  res_block(out, prefix + ".rb1", in, hidden);
  res_block(out, prefix + ".rb2", in + hidden, hidden);
  res_block(out, prefix + ".rb3", hidden, hidden);
}

}  // namespace

std::vector<TensorSpec> expected_tensors(const ModelManifest& m) {
  std::vector<TensorSpec> out;
  decoder(out, "object_sampler", m.object_sampler_input(), m.object_hidden);
  linear(out, "object_sampler.head_t_off", m.object_hidden, 3);
  linear(out, "object_sampler.head_r_off", m.object_hidden, 6);

  decoder(out, "goal_net", m.goal_net_input(), m.goal_hidden);
  linear(out, "goal_net.head_pose", m.goal_hidden, m.pose_size());
  linear(out, "goal_net.head_transl", m.goal_hidden, 3);
  linear(out, "goal_net.head_rh2obj", m.goal_hidden, 3ull * m.rh2obj_points);
  linear(out, "goal_net.head_head", m.goal_hidden, 3);

  out.push_back({"bps.basis", {m.bps_points, 3}});

  const uint64_t hh = m.hyper_hidden, w = m.inr_width, g = m.time_embedding_size();
  out.push_back({"inbetween.norm.mean", {m.inbetween_input()}});
  out.push_back({"inbetween.norm.std", {m.inbetween_input()}});
  linear(out, "inbetween.hyper.fc0", m.inbetween_input(), hh);
  for (uint32_t i = 1; i <= m.hyper_res_blocks; ++i) {
    const std::string name = "inbetween.hyper.res" + std::to_string(i);
    linear(out, name, hh, hh);
    out.push_back({name + ".alpha", {1}});
  }
  linear(out, "inbetween.hyper.connector", hh, m.connector_size());
  for (uint32_t l = 1; l <= m.inr_layers; ++l) {
    const std::string name = "inbetween.inr.l" + std::to_string(l);
    out.push_back({name + ".weight_shared", {w, l == 1 ? g : w + g}});
    out.push_back({name + ".bias_shared", {w}});
  }
  out.push_back({"inbetween.inr.out.weight_shared", {m.inr_output(), w + g}});
  out.push_back({"inbetween.inr.out.bias_shared", {m.inr_output()}});

  std::sort(out.begin(), out.end(), [](const TensorSpec& a, const TensorSpec& b) { return a.name < b.name; });
  return out;
}

std::string network_of(const std::string& tensor_name) { return tensor_name.substr(0, tensor_name.find('.')); }

std::vector<NetworkSize> network_sizes(const ModelManifest& manifest) {
  std::vector<NetworkSize> sizes;
  for (const auto& spec : expected_tensors(manifest)) {
    const std::string network = network_of(spec.name);
    auto it = std::find_if(sizes.begin(), sizes.end(), [&](const NetworkSize& s) { return s.network == network; });
    if (it == sizes.end()) it = sizes.insert(sizes.end(), NetworkSize{network, 0, 0});
    uint64_t n = 1;
    for (uint64_t d : spec.shape) n *= d;
    ++it->tensors;
    it->parameters += n;
  }
  return sizes;
}

}  // namespace toho
