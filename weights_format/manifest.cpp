#include <algorithm>
#include <cmath>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>

#include "toho/error.hpp"
#include "toho/model.hpp"
#include "weights_format/bounded_json.hpp"

namespace toho {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& what) { throw Error("manifest: " + what); }

constexpr double kMinBlendTau = 1e-4;

const json& member(const json& object, const std::string& path, const char* key) {
  const auto it = object.find(key);
  if (it == object.end()) fail(path + key + " is missing");
  return *it;
}

uint32_t positive(const json& object, const std::string& path, const char* key, uint32_t limit = 1u << 20) {
  const json& value = member(object, path, key);
  if (!value.is_number_unsigned() || value.get<uint64_t>() == 0 || value.get<uint64_t>() > limit) {
    fail(path + key + " must be an integer in 1.." + std::to_string(limit) + ", found " + weights::json_excerpt(value));
  }
  return value.get<uint32_t>();
}

double positive_real(const json& object, const std::string& path, const char* key, double limit) {
  const json& value = member(object, path, key);
  if (!value.is_number() || !(value.get<double>() > 0.0) || value.get<double>() > limit) {
    fail(path + key + " must be a number in (0, " + json(limit).dump() + "], found " + weights::json_excerpt(value));
  }
  return value.get<double>();
}

const json& section(const json& root, const char* key) {
  const json& value = member(root, "", key);
  if (!value.is_object()) fail(std::string(key) + " must be an object");
  return value;
}

std::vector<std::string> names(const json& root, const char* key) {
  const json& value = member(root, "", key);
  if (!value.is_array() || value.empty()) fail(std::string(key) + " must be a non-empty array of names");
  std::vector<std::string> out;
  for (const auto& name : value) {
    if (!name.is_string() || name.get_ref<const std::string&>().empty()) {
      fail(std::string(key) + " entry " + weights::json_excerpt(name) + " is not a non-empty string");
    }
    out.push_back(name.get<std::string>());
  }
  return out;
}

std::string envelope_keys() {
  std::string keys;
  for (const auto& field : kEnvelopeFields) keys += (keys.empty() ? "" : ", ") + std::string(field.key);
  return keys;
}

// "envelope": every key optional, each [min, max], two finite numbers with min <= max.
ModelEnvelope read_envelope(const json& value) {
  if (!value.is_object()) fail("envelope must be an object, found " + weights::json_excerpt(value));
  ModelEnvelope envelope;
  for (auto it = value.begin(); it != value.end(); ++it) {
    // Not a structured binding: clang before 16 cannot capture one in the lambda.
    const std::string& key = it.key();
    const json& range = it.value();
    const auto field = std::find_if(std::begin(kEnvelopeFields), std::end(kEnvelopeFields),
                                    [&](const EnvelopeField& f) { return key == f.key; });
    if (field == std::end(kEnvelopeFields))
      fail("envelope." + key + " is not an envelope key (" + envelope_keys() + ")");
    const std::string expected = "envelope." + key + " must be [min, max], two finite numbers with min <= max, found ";
    if (!range.is_array() || range.size() != 2 || !range[0].is_number() || !range[1].is_number()) {
      fail(expected + weights::json_excerpt(range));
    }
    const EnvelopeRange r{range[0].get<double>(), range[1].get<double>()};
    if (!std::isfinite(r.min) || !std::isfinite(r.max) || r.min > r.max) fail(expected + weights::json_excerpt(range));
    envelope.*(field->range) = r;
  }
  return envelope;
}

json envelope_json(const ModelEnvelope& envelope) {
  json out = json::object();
  for (const auto& field : kEnvelopeFields) {
    if (const auto& r = envelope.*(field.range)) out[field.key] = {r->min, r->max};
  }
  return out;
}

}  // namespace

uint32_t ModelManifest::object_sampler_input() const {
  return object_latent + static_cast<uint32_t>(tasks.size()) + betas + 3 + 6;
}

uint32_t ModelManifest::goal_net_input() const {
  return betas + 3 + bps_points + static_cast<uint32_t>(goal_tasks.size()) + goal_latent;
}

uint64_t ModelManifest::connector_size() const {
  const uint64_t g = time_embedding_size();
  uint64_t total = 0;
  for (uint32_t l = 1; l <= inr_layers; ++l) {
    const uint64_t in = l == 1 ? g : inr_width + g;
    total += uint64_t{fmm_rank} * (inr_width + in) + inr_width;
  }
  total += uint64_t{fmm_rank} * (inr_output() + inr_width + g) + inr_output();
  return total;
}

ModelManifest ModelManifest::from_json(std::string_view text) {
  const json root = weights::parse_bounded_json(text, "manifest");
  if (!root.is_object()) fail("not a JSON object");
  ModelManifest m;
  const json& format = member(root, "", "format");
  if (format != "toho-weights") fail("format must be \"toho-weights\", found " + weights::json_excerpt(format));
  const json& version = member(root, "", "version");
  if (version != 1)
    fail("version " + weights::json_excerpt(version) + " is not supported (this engine reads version 1)");
  const json& provenance = member(root, "", "provenance");
  if (!provenance.is_string()) fail("provenance must be a string");
  m.provenance = provenance.get<std::string>();

  m.tasks = names(root, "tasks");
  m.goal_tasks = names(root, "goal_tasks");
  std::set<std::string> distinct(m.tasks.begin(), m.tasks.end());
  if (distinct.size() != m.tasks.size()) fail("tasks has a name twice");
  if (distinct.count("touch")) fail("tasks must not contain \"touch\" (it is the first goal task)");
  std::vector<std::string> expected_goal{"touch"};
  expected_goal.insert(expected_goal.end(), m.tasks.begin(), m.tasks.end());
  if (m.goal_tasks != expected_goal)
    fail("goal_tasks must be [\"touch\"] followed by tasks, found " +
         weights::json_excerpt(member(root, "", "goal_tasks")));

  const json& body = section(root, "body");
  m.joints = positive(body, "body.", "joints", 1024);
  m.betas = positive(body, "body.", "betas", 400);
  const json& sampler = section(root, "object_sampler");
  m.object_latent = positive(sampler, "object_sampler.", "latent_dim");
  m.object_hidden = positive(sampler, "object_sampler.", "hidden");
  const json& goal = section(root, "goal_net");
  m.goal_latent = positive(goal, "goal_net.", "latent_dim");
  m.goal_hidden = positive(goal, "goal_net.", "hidden");
  m.rh2obj_points = positive(goal, "goal_net.", "rh2obj_points");
  const json& bps = section(root, "bps");
  m.bps_points = positive(bps, "bps.", "points");
  m.bps_radius = positive_real(bps, "bps.", "radius", 100.0);
  const json& inbetween = section(root, "inbetween");
  m.hyper_hidden = positive(inbetween, "inbetween.", "hyper_hidden");
  m.hyper_res_blocks = positive(inbetween, "inbetween.", "hyper_res_blocks", 64);
  m.inr_layers = positive(inbetween, "inbetween.", "layers", 64);
  m.inr_width = positive(inbetween, "inbetween.", "width");
  m.fmm_rank = positive(inbetween, "inbetween.", "rank", 4096);
  m.time_frequencies = positive(inbetween, "inbetween.", "time_frequencies", 30);
  const json& contact = member(inbetween, "inbetween.", "contact_head");
  if (!contact.is_boolean())
    fail("inbetween.contact_head must be true or false, found " + weights::json_excerpt(contact));
  m.contact_head = contact.get<bool>();
  m.contact_markers = positive(inbetween, "inbetween.", "contact_markers", 1024);
  m.blend_tau = positive_real(inbetween, "inbetween.", "blend_tau", 0.5);
  // The blend divides by it in float32: below this it is 0 or its reciprocal overflows.
  if (m.blend_tau < kMinBlendTau) {
    fail("inbetween.blend_tau must be at least " + json(kMinBlendTau).dump() +
         " (a blend over less than a frame of any "
         "rate the engine runs), found " +
         weights::json_excerpt(member(inbetween, "inbetween.", "blend_tau")));
  }
  if (const auto envelope = root.find("envelope"); envelope != root.end()) m.envelope = read_envelope(*envelope);
  // Every tensor must stay indexable with 32 bits in the kernels.
  if (m.connector_size() * m.hyper_hidden > 0xffffffffull) {
    fail("inbetween sizes make a connector of " + std::to_string(m.connector_size()) + " x " +
         std::to_string(m.hyper_hidden) + " weights, over the 2^32 limit");
  }
  return m;
}

std::string ModelManifest::to_json() const {
  json root = {
      {"format", format},
      {"version", version},
      {"provenance", provenance},
      {"tasks", tasks},
      {"goal_tasks", goal_tasks},
      {"body", {{"joints", joints}, {"betas", betas}}},
      {"object_sampler", {{"latent_dim", object_latent}, {"hidden", object_hidden}}},
      {"goal_net", {{"latent_dim", goal_latent}, {"hidden", goal_hidden}, {"rh2obj_points", rh2obj_points}}},
      {"bps", {{"points", bps_points}, {"radius", bps_radius}}},
      {"inbetween",
       {{"hyper_hidden", hyper_hidden},
        {"hyper_res_blocks", hyper_res_blocks},
        {"layers", inr_layers},
        {"width", inr_width},
        {"rank", fmm_rank},
        {"time_frequencies", time_frequencies},
        {"contact_head", contact_head},
        {"contact_markers", contact_markers},
        {"blend_tau", blend_tau}}},
  };
  if (envelope) root["envelope"] = envelope_json(*envelope);
  return root.dump();
}

ModelManifest manifest_preset(std::string_view name) {
  ModelManifest m;
  m.tasks = {"lift", "pass", "offhand", "drink", "pour", "inspect"};
  m.goal_tasks = {"touch"};
  m.goal_tasks.insert(m.goal_tasks.end(), m.tasks.begin(), m.tasks.end());
  if (name == "paper") return m;
  if (name == "demo") {
    m.object_hidden = m.goal_hidden = 64;
    m.hyper_hidden = 128;
    m.inr_width = 64;
    m.inr_layers = 3;
    m.fmm_rank = 4;
    return m;
  }
  throw Error("unknown preset '" + std::string(name) + "' (presets: paper, demo)");
}

}  // namespace toho
