// The cVAE decoder D of stages 1 and 2 on the backend's linear op, and its input builders.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <tuple>
#include <utility>

#include "toho/decoder.hpp"
#include "toho/error.hpp"
#include "weights_format/model_layout.hpp"

namespace toho {
namespace {

using Shape = std::vector<uint64_t>;

// A host linear: out x in weights, row-major, and out biases (empty: none).
struct HostLinear {
  std::vector<float> weight, bias;
};

class DecoderWeights {
 public:
  DecoderWeights(const Model& model, std::string where) : model_(model), where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& message) const { throw Error(where_ + ": " + message); }

  const HostTensor& get(const std::string& name, const Shape& shape) const {
    const auto it = model_.tensors.find(name);
    if (it == model_.tensors.end()) fail("the model has no tensor '" + name + "'");
    const HostTensor& t = it->second;
    if (t.shape != shape) {
      fail("tensor '" + name + "' has shape " + weights::shape_text(t.shape) + ", the manifest implies " +
           weights::shape_text(shape));
    }
    uint64_t elements = 1;
    for (const uint64_t d : shape) elements *= d;
    if (t.values.size() != elements) {
      fail("tensor '" + name + "' holds " + std::to_string(t.values.size()) + " values, its shape " +
           weights::shape_text(shape) + " needs " + std::to_string(elements));
    }
    return t;
  }

  // `name`.weight (out x in) and `name`.bias (out), as stored.
  HostLinear linear(const std::string& name, uint32_t in, uint32_t out) const {
    return {get(name + ".weight", {out, in}).values, get(name + ".bias", {out}).values};
  }

 private:
  const Model& model_;
  std::string where_;
};

// Columns [first, first + count) of an out x in row-major matrix.
std::vector<float> columns(const std::vector<float>& weight, uint32_t in, uint32_t first, uint32_t count) {
  const size_t out = weight.size() / in;
  std::vector<float> part(out * count);
  for (size_t i = 0; i < out; ++i) {
    std::copy_n(weight.begin() + static_cast<std::ptrdiff_t>(i * in + first), count,
                part.begin() + static_cast<std::ptrdiff_t>(i * count));
  }
  return part;
}

// W·Norm(x) + b = (W / std)·x + (b - (W / std)·mean), in double, so that the device reads the
// raw input and no pass applies the Norm on its own.
HostLinear fold_norm(const std::vector<float>& weight, const std::vector<float>& bias, const std::vector<float>& mean,
                     const std::vector<float>& std_dev) {
  const size_t in = mean.size(), out = weight.size() / in;
  HostLinear folded{std::vector<float>(weight.size()), std::vector<float>(out)};
  for (size_t i = 0; i < out; ++i) {
    double shift = 0.0;
    for (size_t j = 0; j < in; ++j) {
      const double scaled = double{weight[i * in + j]} / std_dev[j];
      folded.weight[i * in + j] = static_cast<float>(scaled);
      shift += scaled * mean[j];
    }
    folded.bias[i] = static_cast<float>(double{bias[i]} - shift);
  }
  return folded;
}

Tensor upload(Backend& backend, std::span<const float> values) {
  Tensor t = backend.create_tensor(values.size());
  backend.write(t, values);
  return t;
}

struct NetworkShape {
  uint32_t input = 0, hidden = 0;
  std::vector<std::pair<std::string, uint32_t>> heads;  // docs/MODEL.md order
};

NetworkShape network_shape(const ModelManifest& m, std::string_view prefix) {
  if (prefix == "object_sampler") return {m.object_sampler_input(), m.object_hidden, {{"t_off", 3}, {"r_off", 6}}};
  if (prefix == "goal_net") {
    return {m.goal_net_input(),
            m.goal_hidden,
            {{"pose", m.pose_size()}, {"transl", 3}, {"rh2obj", 3 * m.rh2obj_points}, {"head", 3}}};
  }
  throw Error("cvae decoder: unknown network '" + std::string(prefix) + "'; expected object_sampler or goal_net");
}

struct InputPart {
  const char* name;
  std::span<const float> values;
  uint32_t width;
};

// Row r of the result is the parts' rows r side by side, in the order given.
std::vector<float> concatenate_rows(const char* what, uint32_t rows, uint32_t expected_width,
                                    std::initializer_list<InputPart> parts) {
  uint32_t width = 0;
  for (const auto& part : parts) {
    if (part.values.size() != uint64_t{rows} * part.width) {
      throw Error(std::string(what) + ": " + part.name + " has " + std::to_string(part.values.size()) + " values; " +
                  std::to_string(rows) + " rows x " + std::to_string(part.width) + " need " +
                  std::to_string(uint64_t{rows} * part.width));
    }
    for (size_t i = 0; i < part.values.size(); ++i) {
      if (!std::isfinite(part.values[i])) {
        throw Error(std::string(what) + ": " + part.name + " row " + std::to_string(i / part.width) + " column " +
                    std::to_string(i % part.width) + " is not finite");
      }
    }
    width += part.width;
  }
  if (width != expected_width) {  // only a manifest inconsistent with its own derived sizes
    throw Error(std::string(what) + ": the parts make " + std::to_string(width) + " columns, the manifest says " +
                std::to_string(expected_width));
  }
  std::vector<float> out(uint64_t{rows} * width);
  for (uint64_t r = 0; r < rows; ++r) {
    auto dst = out.begin() + static_cast<std::ptrdiff_t>(r * width);
    for (const auto& part : parts) {
      const auto src = part.values.begin() + static_cast<std::ptrdiff_t>(r * part.width);
      dst = std::copy(src, src + part.width, dst);
    }
  }
  return out;
}

}  // namespace

CvaeDecoder::CvaeDecoder(Backend& backend, const Model& model, std::string_view prefix)
    : backend_(backend), prefix_(prefix) {
  const NetworkShape shape = network_shape(model.manifest, prefix);
  const uint32_t in = shape.input, hidden = shape.hidden;
  input_size_ = in, hidden_size_ = hidden;
  const DecoderWeights w(model, "cvae decoder '" + prefix_ + "'");
  const std::string p = prefix_ + ".";

  const auto& mean = w.get(p + "norm.mean", {in}).values;
  const auto& std_dev = w.get(p + "norm.std", {in}).values;
  for (uint32_t j = 0; j < in; ++j) {
    if (!(std_dev[j] > 0.0f)) {
      w.fail("tensor '" + p + "norm.std' [" + std::to_string(j) + "] is " + std::to_string(std_dev[j]) +
             "; a standard deviation must be > 0");
    }
  }
  auto make = [&](const HostLinear& host, uint32_t layer_in) {
    Layer layer;
    layer.in = layer_in;
    layer.out = static_cast<uint32_t>(host.weight.size() / layer_in);
    layer.weight = upload(backend_, host.weight);
    if (!host.bias.empty()) layer.bias = upload(backend_, host.bias);
    return layer;
  };

  // rb1 (in -> hidden) reads x0 only.
  const HostLinear rb1_fc1 = w.linear(p + "rb1.fc1", in, hidden);
  rb1_fc1_ = make(fold_norm(rb1_fc1.weight, rb1_fc1.bias, mean, std_dev), in);
  rb1_shortcut_is_fc3_ = in != hidden;
  if (rb1_shortcut_is_fc3_) {
    const HostLinear fc3 = w.linear(p + "rb1.fc3", in, hidden);
    rb1_shortcut_ = make(fold_norm(fc3.weight, fc3.bias, mean, std_dev), in);
  } else {
    // The shortcut is x0 itself; the identity with the Norm folded in gives it.
    std::vector<float> identity(uint64_t{in} * in, 0.0f);
    for (uint32_t j = 0; j < in; ++j) identity[uint64_t{j} * in + j] = 1.0f;
    rb1_shortcut_ = make(fold_norm(identity, std::vector<float>(in, 0.0f), mean, std_dev), in);
  }
  rb1_fc2_ = make(w.linear(p + "rb1.fc2", hidden, hidden), hidden);

  // rb2 (in + hidden -> hidden): the x0 columns carry the Norm, the x columns the bias (with
  // the Norm's shift), so that the second op is the same kernel variant as every fc2.
  for (const auto& [name, x0_part, x_part] :
       {std::tuple{"fc1", &rb2_fc1_x0_, &rb2_fc1_x_}, std::tuple{"fc3", &rb2_fc3_x0_, &rb2_fc3_x_}}) {
    const HostLinear full = w.linear(p + "rb2." + name, in + hidden, hidden);
    HostLinear folded = fold_norm(columns(full.weight, in + hidden, 0, in), full.bias, mean, std_dev);
    *x_part = make({columns(full.weight, in + hidden, in, hidden), std::move(folded.bias)}, hidden);
    folded.bias.clear();
    *x0_part = make(folded, in);
  }
  rb2_fc2_ = make(w.linear(p + "rb2.fc2", hidden, hidden), hidden);

  // rb3 (hidden -> hidden): the shortcut is its input.
  rb3_fc1_ = make(w.linear(p + "rb3.fc1", hidden, hidden), hidden);
  rb3_fc2_ = make(w.linear(p + "rb3.fc2", hidden, hidden), hidden);

  // The heads as one linear: their weight rows and biases stacked in head order.
  HostLinear stacked;
  for (const auto& [name, size] : shape.heads) {
    const HostLinear head = w.linear(p + "head_" + name, hidden, size);
    heads_.push_back({name, output_size_, size});
    output_size_ += size;
    stacked.weight.insert(stacked.weight.end(), head.weight.begin(), head.weight.end());
    stacked.bias.insert(stacked.bias.end(), head.bias.begin(), head.bias.end());
  }
  heads_layer_ = make(stacked, hidden);
}

const CvaeDecoder::Head& CvaeDecoder::head(std::string_view name) const {
  for (const auto& h : heads_) {
    if (h.name == name) return h;
  }
  throw Error("cvae decoder '" + prefix_ + "': no head named '" + std::string(name) + "'");
}

void CvaeDecoder::record(const Layer& layer, const Tensor& x, uint32_t rows, Activation activation,
                         const Tensor* residual, Tensor& y) const {
  LinearParams p;
  p.rows = rows, p.in_features = layer.in, p.out_features = layer.out;
  p.activation = activation;
  p.residual = residual != nullptr ? ResidualMode::before_activation : ResidualMode::none;
  p.has_bias = layer.bias.valid();
  backend_.linear(p, {&x, &layer.weight, p.has_bias ? &layer.bias : nullptr, residual, &y});
}

Tensor CvaeDecoder::forward(const Tensor& x, uint32_t rows) const {
  const std::string where = "cvae decoder '" + prefix_ + "': ";
  if (rows == 0) throw Error(where + "rows must be > 0");
  if (!x.valid() || x.size() < uint64_t{rows} * input_size_) {
    throw Error(where + "x has " + std::to_string(x.valid() ? x.size() : 0) + " elements; " + std::to_string(rows) +
                " rows x " + std::to_string(input_size_) + " inputs need " +
                std::to_string(uint64_t{rows} * input_size_));
  }
  const uint64_t widest = std::max({input_size_, hidden_size_, output_size_});
  if (4ull * rows * widest > backend_.max_op_tensor_bytes()) {
    throw Error(where + std::to_string(rows) + " rows of " + std::to_string(widest) + " floats exceed the backend's " +
                std::to_string(backend_.max_op_tensor_bytes()) + " bytes per tensor; run the rows in smaller batches");
  }
  const auto lrelu = Activation::leaky_relu;  // slope 0.2 on both backends, as docs/MODEL.md's LReLU
  const uint64_t hidden_elements = uint64_t{rows} * hidden_size_;
  auto hidden_tensor = [&] { return backend_.create_tensor(hidden_elements); };

  // The residual-before-activation mode, y = act(X W^T + b + R), gives both the ResBlock's
  // y = LReLU(fc2(h) + s) and a split linear W_x0 x0 + W_x x (R = the x0 part, in place).
  // rb1: x1 = LReLU(fc2(LReLU(fc1(x0))) + s1), s1 = LReLU(fc3(x0)) or x0.
  Tensor h1 = hidden_tensor(), x1 = hidden_tensor();
  record(rb1_fc1_, x, rows, lrelu, nullptr, h1);
  record(rb1_shortcut_, x, rows, rb1_shortcut_is_fc3_ ? lrelu : Activation::none, nullptr, x1);
  record(rb1_fc2_, h1, rows, lrelu, &x1, x1);

  // rb2 on concat[x0, x1]: h2 = LReLU(fc1_x0(x0) + fc1_x(x1)), s2 likewise with fc3.
  Tensor h2 = hidden_tensor(), x2 = hidden_tensor();
  record(rb2_fc1_x0_, x, rows, Activation::none, nullptr, h2);
  record(rb2_fc1_x_, x1, rows, lrelu, &h2, h2);
  record(rb2_fc3_x0_, x, rows, Activation::none, nullptr, x2);
  record(rb2_fc3_x_, x1, rows, lrelu, &x2, x2);
  record(rb2_fc2_, h2, rows, lrelu, &x2, x2);

  // rb3: x3 = LReLU(fc2(LReLU(fc1(x2))) + x2), in place over x2.
  Tensor h3 = hidden_tensor();
  record(rb3_fc1_, x2, rows, lrelu, nullptr, h3);
  record(rb3_fc2_, h3, rows, lrelu, &x2, x2);

  Tensor out = backend_.create_tensor(uint64_t{rows} * output_size_);
  record(heads_layer_, x2, rows, Activation::none, nullptr, out);
  return out;
}

std::vector<float> object_sampler_input(const ModelManifest& m, uint32_t rows, const ObjectSamplerInputParts& parts) {
  return concatenate_rows("object_sampler_input", rows, m.object_sampler_input(),
                          {{"z", parts.z, m.object_latent},
                           {"task_onehot", parts.task_onehot, static_cast<uint32_t>(m.tasks.size())},
                           {"betas", parts.betas, m.betas},
                           {"t_o_init", parts.t_o_init, 3},
                           {"r_o_init", parts.r_o_init, 6}});
}

std::vector<float> goal_net_input(const ModelManifest& m, uint32_t rows, const GoalNetInputParts& parts) {
  return concatenate_rows("goal_net_input", rows, m.goal_net_input(),
                          {{"betas", parts.betas, m.betas},
                           {"t_o", parts.t_o, 3},
                           {"bps", parts.bps, m.bps_points},
                           {"goal_onehot", parts.goal_onehot, static_cast<uint32_t>(m.goal_tasks.size())},
                           {"z", parts.z, m.goal_latent}});
}

std::vector<float> one_hot(std::span<const std::string> names, std::string_view name) {
  std::vector<float> v(names.size(), 0.0f);
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw Error("one_hot: unknown task '" + std::string(name) + "'; the model knows " + known);
  }
  v[static_cast<size_t>(it - names.begin())] = 1.0f;
  return v;
}

}  // namespace toho
