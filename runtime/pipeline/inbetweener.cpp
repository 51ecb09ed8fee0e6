// The motion inbetweener on any backend: the hypernetwork as linear layers, FMM synthesis into
// per-sequence weights kept in a Motion, and chunked evaluation of the INR over ragged τ.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "runtime/math/motion_math.hpp"
#include "toho/error.hpp"
#include "toho/inbetween.hpp"
#include "toho/tau_schedule.hpp"

namespace toho {
namespace {

uint32_t round_up4(uint32_t n) { return (n + 3) & ~3u; }

const HostTensor& tensor(const Model& model, const std::string& name) {
  const auto it = model.tensors.find(name);
  if (it == model.tensors.end()) throw Error("inbetweener: the model has no tensor '" + name + "'");
  return it->second;
}

Tensor upload(Backend& backend, std::span<const float> values) {
  Tensor t = backend.create_tensor(values.size());
  backend.write(t, values);
  return t;
}

// Times one phase: when profiling, the phase ends with finish() so its work is counted in it.
class PhaseTimer {
 public:
  PhaseTimer(Backend& backend, InbetweenProfile* profile) : backend_(backend), profile_(profile) {}
  void end(double InbetweenProfile::*field) {
    if (profile_ == nullptr) return;
    backend_.finish();
    const auto now = std::chrono::steady_clock::now();
    profile_->*field += std::chrono::duration<double>(now - start_).count();
    start_ = now;
  }

 private:
  Backend& backend_;
  InbetweenProfile* profile_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace

// One INR layer's shared weights and where its A, B and db sit in a connector row.
struct InrLayerWeights {
  uint32_t in = 0, out = 0, w_row_stride = 0;
  uint32_t a_offset = 0, b_offset = 0, db_offset = 0;
  Tensor w_shared, b_shared;
};

struct Inbetweener::Weights {
  ModelManifest manifest;
  Tensor fc0_weight, fc0_bias;  // the input Norm folded in
  std::vector<Tensor> res_weight, res_bias;
  std::vector<float> res_alpha;
  Tensor connector_weight, connector_bias;
  std::vector<InrLayerWeights> layers;  // l1..lL, then the output layer
};

// Sequences [first, first + count) synthesized together: every tensor of a group fits one op.
struct Inbetweener::Group {
  uint32_t first = 0, count = 0;
  std::vector<Tensor> weight, bias;  // per INR layer: count x out x w_row_stride, count x out
  Tensor key_rotations, key_translations;
};

struct Motion::State {
  Backend* backend = nullptr;
  std::shared_ptr<const Inbetweener::Weights> weights;
  uint32_t sequences = 0;
  std::vector<Inbetweener::Group> groups;
};

Inbetweener::Inbetweener(Backend& backend, const Model& model, uint32_t max_group_sequences)
    : backend_(backend), max_group_sequences_(max_group_sequences) {
  auto w = std::make_shared<Weights>();
  const ModelManifest& m = model.manifest;
  w->manifest = m;
  const uint32_t in_h = m.inbetween_input(), hh = m.hyper_hidden;

  // fc0(Norm(x)) = (W / std) x + (b - (W / std) mean): one linear layer instead of two passes.
  const auto& mean = tensor(model, "inbetween.norm.mean").values;
  const auto& std_dev = tensor(model, "inbetween.norm.std").values;
  const auto& fc0 = tensor(model, "inbetween.hyper.fc0.weight").values;
  const auto& fc0_b = tensor(model, "inbetween.hyper.fc0.bias").values;
  for (size_t j = 0; j < std_dev.size(); ++j) {
    if (!(std_dev[j] > 0.0f)) {
      throw Error("inbetweener: inbetween.norm.std[" + std::to_string(j) + "] is " + std::to_string(std_dev[j]) +
                  "; a standard deviation must be > 0");
    }
  }
  std::vector<float> folded(fc0.size()), folded_bias(hh);
  for (uint32_t i = 0; i < hh; ++i) {
    double shift = 0.0;
    for (uint32_t j = 0; j < in_h; ++j) {
      const double scaled = double{fc0[i * in_h + j]} / std_dev[j];
      folded[i * in_h + j] = static_cast<float>(scaled);
      shift += scaled * mean[j];
    }
    folded_bias[i] = static_cast<float>(fc0_b[i] - shift);
  }
  w->fc0_weight = upload(backend, folded);
  w->fc0_bias = upload(backend, folded_bias);
  for (uint32_t i = 1; i <= m.hyper_res_blocks; ++i) {
    const std::string name = "inbetween.hyper.res" + std::to_string(i);
    w->res_weight.push_back(upload(backend, tensor(model, name + ".weight").values));
    w->res_bias.push_back(upload(backend, tensor(model, name + ".bias").values));
    w->res_alpha.push_back(tensor(model, name + ".alpha").values.at(0));
  }
  w->connector_weight = upload(backend, tensor(model, "inbetween.hyper.connector.weight").values);
  w->connector_bias = upload(backend, tensor(model, "inbetween.hyper.connector.bias").values);

  const uint32_t g = m.time_embedding_size();
  uint32_t offset = 0;
  for (uint32_t l = 0; l <= m.inr_layers; ++l) {
    const bool output = l == m.inr_layers;
    const std::string name = output ? "inbetween.inr.out" : "inbetween.inr.l" + std::to_string(l + 1);
    InrLayerWeights layer;
    layer.in = l == 0 ? g : m.inr_width + g;
    layer.out = output ? m.inr_output() : m.inr_width;
    layer.w_row_stride = round_up4(layer.in);
    layer.a_offset = offset;
    layer.b_offset = layer.a_offset + layer.out * m.fmm_rank;
    layer.db_offset = layer.b_offset + m.fmm_rank * layer.in;
    offset = layer.db_offset + layer.out;
    layer.w_shared = upload(backend, tensor(model, name + ".weight_shared").values);
    layer.b_shared = upload(backend, tensor(model, name + ".bias_shared").values);
    w->layers.push_back(std::move(layer));
  }
  if (offset != m.connector_size()) {
    throw Error("inbetweener: the INR layers use " + std::to_string(offset) + " connector outputs, the manifest says " +
                std::to_string(m.connector_size()));
  }
  weights_ = std::move(w);
}

Inbetweener::~Inbetweener() = default;

const ModelManifest& Inbetweener::manifest() const { return weights_->manifest; }

Motion Inbetweener::synthesize(std::span<const SegmentKeyframes> segments, InbetweenProfile* profile) const {
  const ModelManifest& m = weights_->manifest;
  if (segments.empty()) throw Error("inbetweener: no segments to synthesize");
  const uint32_t pose = m.pose_size(), in_h = m.inbetween_input(), joints = m.joints;
  const auto sequences = static_cast<uint32_t>(segments.size());

  std::vector<float> x_h(uint64_t{sequences} * in_h), key_rotations(uint64_t{sequences} * 2 * joints * 9),
      key_translations(uint64_t{sequences} * 6);
  for (uint32_t s = 0; s < sequences; ++s) {
    const auto& seg = segments[s];
    const std::string where = "inbetweener: segment " + std::to_string(s) + ": ";
    for (const auto* p : {&seg.start_pose, &seg.end_pose}) {
      if (p->size() != pose) {
        throw Error(where + (p == &seg.start_pose ? "start_pose" : "end_pose") + " has " + std::to_string(p->size()) +
                    " values, the model needs " + std::to_string(pose) + " (6D x " + std::to_string(joints) +
                    " joints)");
      }
      for (size_t i = 0; i < p->size(); ++i) {
        if (!std::isfinite((*p)[i])) {
          throw Error(where + (p == &seg.start_pose ? "start_pose" : "end_pose") + "[" + std::to_string(i) +
                      "] is not finite");
        }
      }
    }
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(seg.start_translation[c]) || !std::isfinite(seg.end_translation[c])) {
        throw Error(where + "a translation is not finite");
      }
    }
    float* row = x_h.data() + uint64_t{s} * in_h;
    std::copy(seg.start_pose.begin(), seg.start_pose.end(), row);
    std::copy(seg.end_pose.begin(), seg.end_pose.end(), row + pose);
    for (int c = 0; c < 3; ++c) {
      row[2 * pose + c] = seg.end_translation[c] - seg.start_translation[c];
      key_translations[s * 6 + c] = seg.start_translation[c];
      key_translations[s * 6 + 3 + c] = seg.end_translation[c];
    }
    for (uint32_t j = 0; j < joints; ++j) {
      const auto start = runtime::rotation_from_6d(seg.start_pose.data() + 6 * j);
      const auto end = runtime::rotation_from_6d(seg.end_pose.data() + 6 * j);
      std::copy(start.begin(), start.end(), key_rotations.begin() + (uint64_t{s} * 2 * joints + j) * 9);
      std::copy(end.begin(), end.end(), key_rotations.begin() + ((uint64_t{s} * 2 + 1) * joints + j) * 9);
    }
  }

  auto group_size = std::min(sequences, group_capacity());
  if (max_group_sequences_ > 0) group_size = std::min(group_size, max_group_sequences_);

  auto state = std::make_shared<Motion::State>();
  state->backend = &backend_;
  state->weights = weights_;
  state->sequences = sequences;
  PhaseTimer timer(backend_, profile);
  for (uint32_t first = 0; first < sequences; first += group_size) {
    const uint32_t n = std::min(group_size, sequences - first);
    const Tensor input =
        upload(backend_, std::span<const float>(x_h).subspan(uint64_t{first} * in_h, uint64_t{n} * in_h));
    const uint64_t rotations_per_sequence = 2ull * joints * 9;
    Tensor rotations = upload(
        backend_,
        std::span<const float>(key_rotations).subspan(first * rotations_per_sequence, n * rotations_per_sequence));
    Tensor translations = upload(backend_, std::span<const float>(key_translations).subspan(first * 6ull, n * 6ull));
    state->groups.push_back(synthesize_group(input, std::move(rotations), std::move(translations), first, n, profile));
  }
  return Motion(std::move(state));
}

uint32_t Inbetweener::group_capacity() const {
  const ModelManifest& m = weights_->manifest;
  // As many sequences per group as keep its largest tensor within one op's binding limit.
  const auto connector_size = static_cast<uint32_t>(m.connector_size());
  uint64_t bytes_per_sequence = 4ull * std::max<uint64_t>(connector_size, m.inbetween_input());
  for (const auto& layer : weights_->layers) {
    bytes_per_sequence = std::max<uint64_t>(bytes_per_sequence, 4ull * layer.out * layer.w_row_stride);
  }
  const uint64_t limit = std::min<uint64_t>(backend_.max_op_tensor_bytes(), 1ull << 40);
  if (bytes_per_sequence > limit) {
    throw Error("inbetweener: one sequence's synthesized weights take " + std::to_string(bytes_per_sequence) +
                " bytes, over the backend's limit of " + std::to_string(limit) + " per tensor");
  }
  return static_cast<uint32_t>(std::min<uint64_t>(limit / bytes_per_sequence, 1u << 30));
}

Inbetweener::Group Inbetweener::synthesize_group(const Tensor& input, Tensor key_rotations, Tensor key_translations,
                                                 uint32_t first, uint32_t n, InbetweenProfile* profile) const {
  const ModelManifest& m = weights_->manifest;
  const uint32_t in_h = m.inbetween_input(), hh = m.hyper_hidden;
  const auto connector_size = static_cast<uint32_t>(m.connector_size());
  PhaseTimer timer(backend_, profile);
  Group group;
  group.first = first;
  group.count = n;
  Tensor h = backend_.create_tensor(uint64_t{n} * hh), h_next = backend_.create_tensor(uint64_t{n} * hh);
  LinearParams p;
  p.rows = n, p.in_features = in_h, p.out_features = hh, p.activation = Activation::relu;
  backend_.linear(p, {&input, &weights_->fc0_weight, &weights_->fc0_bias, nullptr, &h});
  for (size_t i = 0; i < weights_->res_weight.size(); ++i) {
    // h = h + alpha * ReLU(res(h))
    LinearParams r = p;
    r.in_features = hh;
    r.residual = ResidualMode::after_activation;
    r.residual_scale = weights_->res_alpha[i];
    backend_.linear(r, {&h, &weights_->res_weight[i], &weights_->res_bias[i], &h, &h_next});
    std::swap(h, h_next);
  }
  Tensor connector = backend_.create_tensor(uint64_t{n} * connector_size);
  LinearParams c = p;
  c.in_features = hh, c.out_features = connector_size, c.activation = Activation::none;
  backend_.linear(c, {&h, &weights_->connector_weight, &weights_->connector_bias, nullptr, &connector});
  timer.end(&InbetweenProfile::hypernetwork_seconds);

  for (const auto& layer : weights_->layers) {
    Tensor weight = backend_.create_tensor(uint64_t{n} * layer.out * layer.w_row_stride);
    Tensor bias = backend_.create_tensor(uint64_t{n} * layer.out);
    const FmmParams f{n,
                      layer.out,
                      layer.in,
                      layer.w_row_stride,
                      m.fmm_rank,
                      connector_size,
                      layer.a_offset,
                      layer.b_offset,
                      layer.db_offset};
    backend_.fmm_synthesize(f, {&connector, &layer.w_shared, &layer.b_shared, &weight, &bias});
    group.weight.push_back(std::move(weight));
    group.bias.push_back(std::move(bias));
  }
  group.key_rotations = std::move(key_rotations);
  group.key_translations = std::move(key_translations);
  timer.end(&InbetweenProfile::synthesis_seconds);
  return group;
}

Motion Inbetweener::synthesize_on_device(const Tensor& x_h, const Tensor& key_rotations, const Tensor& key_translations,
                                         uint32_t sequences) const {
  const ModelManifest& m = weights_->manifest;
  if (sequences == 0) throw Error("inbetweener: no segments to synthesize");
  if (sequences > group_capacity()) {
    throw Error("inbetweener: " + std::to_string(sequences) + " segments from device inputs, but one group holds " +
                std::to_string(group_capacity()) + " on this backend");
  }
  const uint64_t needs[3] = {uint64_t{sequences} * m.inbetween_input(), uint64_t{sequences} * 2 * m.joints * 9,
                             uint64_t{sequences} * 6};
  const Tensor* given[3] = {&x_h, &key_rotations, &key_translations};
  const char* names[3] = {"x_h", "key_rotations", "key_translations"};
  for (int i = 0; i < 3; ++i) {
    if (!given[i]->valid() || given[i]->size() < needs[i]) {
      throw Error(std::string("inbetweener: device input '") + names[i] + "' needs " + std::to_string(needs[i]) +
                  " elements");
    }
  }
  auto state = std::make_shared<Motion::State>();
  state->backend = &backend_;
  state->weights = weights_;
  state->sequences = sequences;
  state->groups.push_back(synthesize_group(x_h, key_rotations, key_translations, 0, sequences, nullptr));
  return Motion(std::move(state));
}

Motion::Motion(std::shared_ptr<const State> state) : state_(std::move(state)) {}

size_t Motion::sequences() const { return state_->sequences; }

size_t Motion::layers() const { return state_->weights->layers.size(); }

SynthesizedLayer Motion::synthesized_layer(size_t layer) const {
  if (layer >= layers()) {
    throw Error("motion: layer " + std::to_string(layer) + " of " + std::to_string(layers()));
  }
  const InrLayerWeights& w = state_->weights->layers[layer];
  SynthesizedLayer out{w.out, w.in, w.w_row_stride, {}, {}};
  for (const auto& group : state_->groups) {
    std::vector<float> weight(group.weight[layer].size()), bias(group.bias[layer].size());
    state_->backend->read(group.weight[layer], weight);
    state_->backend->read(group.bias[layer], bias);
    out.weight.insert(out.weight.end(), weight.begin(), weight.end());
    out.bias.insert(out.bias.end(), bias.begin(), bias.end());
  }
  return out;
}

void Motion::evaluate(std::span<const std::vector<float>> taus, uint32_t chunk_frames, const FrameSink& sink,
                      InbetweenProfile* profile) const {
  const State& st = *state_;
  const ModelManifest& m = st.weights->manifest;
  Backend& backend = *st.backend;
  if (taus.size() != st.sequences) {
    throw Error("motion: " + std::to_string(taus.size()) + " tau vectors for " + std::to_string(st.sequences) +
                " sequences");
  }
  if (chunk_frames == 0) throw Error("motion: chunk_frames must be > 0");
  uint64_t total = 0;
  for (size_t s = 0; s < taus.size(); ++s) {
    validate_tau(taus[s], "tau for sequence " + std::to_string(s));
    total += taus[s].size();
  }
  const auto capacity = static_cast<uint32_t>(std::min<uint64_t>(chunk_frames, total));
  const uint32_t width_stride = round_up4(m.inr_width), y_stride = round_up4(m.inr_output());
  const uint32_t joints = m.joints, contacts = m.contact_head ? m.contact_markers : 0;
  Tensor tau = backend.create_tensor(capacity);
  Tensor act_a = backend.create_tensor(uint64_t{capacity} * width_stride);
  Tensor act_b = backend.create_tensor(uint64_t{capacity} * width_stride);
  Tensor y = backend.create_tensor(uint64_t{capacity} * y_stride);
  Tensor rotations = backend.create_tensor(uint64_t{capacity} * joints * 9);
  Tensor translations = backend.create_tensor(uint64_t{capacity} * 3);
  Tensor contact_logits = contacts > 0 ? backend.create_tensor(uint64_t{capacity} * contacts) : Tensor();
  std::vector<float> host_tau(capacity), host_rotations(uint64_t{capacity} * joints * 9),
      host_translations(uint64_t{capacity} * 3), host_contacts(uint64_t{capacity} * contacts);

  size_t sequence = 0, position = 0;  // the next frame to place into a chunk
  size_t group_index = 0;
  uint64_t first_frame = 0;
  while (first_frame < total) {
    // A chunk takes frames of one group only: the ops bind that group's weights.
    while (sequence >= st.groups[group_index].first + st.groups[group_index].count) ++group_index;
    const Inbetweener::Group& group = st.groups[group_index];
    std::vector<FramePiece> pieces;
    uint32_t rows = 0;
    while (rows < capacity && sequence < group.first + group.count) {
      const auto& t = taus[sequence];
      const auto take = static_cast<uint32_t>(std::min<uint64_t>(capacity - rows, t.size() - position));
      if (take > 0) {
        pieces.push_back({static_cast<uint32_t>(sequence - group.first), rows, take});
        std::copy_n(t.begin() + static_cast<std::ptrdiff_t>(position), take, host_tau.begin() + rows);
        rows += take;
        position += take;
      }
      if (position == t.size()) ++sequence, position = 0;
    }
    backend.write(tau, std::span<const float>(host_tau.data(), rows));
    record_chunk(group, pieces, rows, tau, act_a, act_b, y, rotations, translations,
                 contacts > 0 ? &contact_logits : nullptr, profile);
    PhaseTimer timer(backend, profile);  // the output op runs in the reads below
    const std::span<float> rot(host_rotations.data(), uint64_t{rows} * joints * 9);
    const std::span<float> trans(host_translations.data(), uint64_t{rows} * 3);
    const std::span<float> cont(host_contacts.data(), uint64_t{rows} * contacts);
    backend.read(rotations, rot);  // the chunk's one submit
    backend.read(translations, trans);
    if (contacts > 0) backend.read(contact_logits, cont);
    timer.end(&InbetweenProfile::output_seconds);
    sink(first_frame, rows, rot, trans, cont);
    first_frame += rows;
  }
}

// The INR layers and the output assembly of one chunk, recorded, nothing read back.
void Motion::record_chunk(const Inbetweener::Group& group, std::span<const FramePiece> pieces, uint32_t rows,
                          const Tensor& tau, Tensor& act_a, Tensor& act_b, Tensor& y, Tensor& rotations,
                          Tensor& translations, Tensor* contact_logits, InbetweenProfile* profile) const {
  PhaseTimer timer(*state_->backend, profile);
  const State& st = *state_;
  const ModelManifest& m = st.weights->manifest;
  Backend& backend = *st.backend;
  const uint32_t width_stride = round_up4(m.inr_width), y_stride = round_up4(m.inr_output());
  const uint32_t joints = m.joints, contacts = m.contact_head ? m.contact_markers : 0;
  Tensor* x = nullptr;
  Tensor* out = &act_a;
  const auto& layers = st.weights->layers;
  for (size_t l = 0; l < layers.size(); ++l) {
    const bool output_layer = l + 1 == layers.size();
    Tensor* target = output_layer ? &y : out;
    InrLayerParams p;
    p.pieces = pieces;
    p.rows = rows;
    p.sequences = group.count;
    p.out_features = layers[l].out;
    p.x_features = l == 0 ? 0 : m.inr_width;
    p.time_frequencies = m.time_frequencies;
    p.x_row_stride = width_stride;
    p.w_row_stride = layers[l].w_row_stride;
    p.y_row_stride = output_layer ? y_stride : width_stride;
    p.activation = output_layer ? Activation::none : Activation::relu;
    backend.inr_layer(p, {x, &tau, &group.weight[l], &group.bias[l], target});
    x = target;
    out = target == &act_a ? &act_b : &act_a;
  }
  timer.end(&InbetweenProfile::inr_seconds);
  InrOutputParams o;
  o.pieces = pieces;
  o.rows = rows;
  o.sequences = group.count;
  o.joints = joints;
  o.y_row_stride = y_stride;
  o.contact_count = contacts;
  o.blend_tau = static_cast<float>(m.blend_tau);
  backend.inr_output(o, {&y, &tau, &group.key_rotations, &group.key_translations, &rotations, &translations,
                         contacts > 0 ? contact_logits : nullptr});
}

void Motion::record(std::span<const FramePiece> pieces, const Tensor& tau, uint32_t rows, Tensor& rotations,
                    Tensor& translations, Tensor* contacts) const {
  const State& st = *state_;
  const ModelManifest& m = st.weights->manifest;
  if (st.groups.size() != 1) throw Error("motion: record() takes a motion of one group (synthesize_on_device)");
  if (rows == 0 || tau.size() < rows) throw Error("motion: record() needs a tau tensor of at least `rows` values");
  for (size_t i = 0; i < pieces.size(); ++i) {
    if (pieces[i].sequence >= st.sequences) {
      throw Error("motion: piece " + std::to_string(i) + " names sequence " + std::to_string(pieces[i].sequence) +
                  " of " + std::to_string(st.sequences));
    }
  }
  Backend& backend = *st.backend;
  const uint32_t width_stride = round_up4(m.inr_width), y_stride = round_up4(m.inr_output());
  Tensor act_a = backend.create_tensor(uint64_t{rows} * width_stride);
  Tensor act_b = backend.create_tensor(uint64_t{rows} * width_stride);
  Tensor y = backend.create_tensor(uint64_t{rows} * y_stride);
  record_chunk(st.groups[0], pieces, rows, tau, act_a, act_b, y, rotations, translations, contacts, nullptr);
}

MotionFrames Motion::evaluate(std::span<const std::vector<float>> taus, InbetweenProfile* profile) const {
  const ModelManifest& m = state_->weights->manifest;
  const uint64_t contacts = m.contact_head ? m.contact_markers : 0;
  MotionFrames frames;
  frames.offsets.push_back(0);
  for (const auto& t : taus) frames.offsets.push_back(frames.offsets.back() + t.size());
  frames.rotations.resize(frames.frames() * m.joints * 9);
  frames.translations.resize(frames.frames() * 3);
  frames.contacts.resize(frames.frames() * contacts);
  evaluate(
      taus, kDefaultChunkFrames,
      [&](uint64_t first, uint64_t, std::span<const float> rot, std::span<const float> trans,
          std::span<const float> cont) {
        std::copy(rot.begin(), rot.end(), frames.rotations.begin() + static_cast<std::ptrdiff_t>(first * m.joints * 9));
        std::copy(trans.begin(), trans.end(), frames.translations.begin() + static_cast<std::ptrdiff_t>(first * 3));
        std::copy(cont.begin(), cont.end(), frames.contacts.begin() + static_cast<std::ptrdiff_t>(first * contacts));
      },
      profile);
  return frames;
}

}  // namespace toho
