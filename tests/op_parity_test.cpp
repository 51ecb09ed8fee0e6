// Every op of toho::Backend on the cpu backend (the reference) and on the Vulkan backend
// (lavapipe, validation on), on the same random inputs, over one table of cases per op (in the
// spirit of ggml's test-backend-ops): odd sizes, one row, one piece, ragged pieces with rows no
// piece covers, strides longer than the rows, pieces longer than a workgroup. Outputs start as a
// sentinel, so a write outside the op's rows shows too. Tolerances: kTolerances, one row per op.
//
// The cases stay on the 17 pipelines the rest of the suite already creates: a cold Mesa cache
// compiles each new one from scratch, about 2 minutes for a register-tile kernel on 2 cores.
// linear's epilogue (activation, residual, bias) is push constants, its kernel is specialized on
// vec4 loads only: register tiles with and without, shared tiles. inr_layer is specialized on
// relu / none and vec4 loads, and the suite only ever runs the vec4 ones (x_features and strides
// multiples of 4), so these do too. Every other kernel has one pipeline.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <numeric>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "runtime/math/motion_math.hpp"
#include "runtime/ops/linear/linear_check.hpp"
#include "tests/backend_fixture.hpp"
#include "tests/refine_scene.hpp"

namespace toho::testing {
namespace {

// |vulkan - cpu| <= abs + rel * |cpu| for every element of every output. Both backends compute
// in fp32 from the same inputs; what differs is summation order, FMA contraction and lavapipe's
// sqrt, exp, sin and cos against glibc's. "Measured": the largest |vulkan - cpu| over the op's
// cases on lavapipe (Mesa 22.3, LLVM 15) against GCC 12 -O3; the bounds leave room for other
// compilers and drivers, whose contraction and transcendentals differ by a few ulps more.
struct Tolerance {
  std::string_view op;
  float abs, rel;
};
constexpr Tolerance kTolerances[] = {
    // Dot products of up to 513 terms in [-1, 1) summed in other orders (tiles, Eigen's blocks):
    // sums reach ~20, a few hundred ulps of the partial sums. Measured 1.5e-5 (63x513x7).
    {"linear", 1e-4f, 1e-5f},
    // 2 sigmoid(A B) with rank <= 8 (lavapipe's exp against Eigen's) times W_shared. Measured 2.4e-7.
    {"fmm_synthesize", 1e-6f, 1e-5f},
    // Up to 45 terms of size ~1, γ(τ) from exactly reduced phases (sin / cos within [-π, π]).
    // Measured 1.4e-6.
    {"inr_layer", 1e-5f, 1e-5f},
    // Gram-Schmidt, then slerp through quaternions in the blend zones. Measured 4.8e-7.
    {"inr_output", 1e-5f, 1e-5f},
    // Two normalizations and a cross product of values ~1. Measured 0 (the same operations in the same order).
    {"rot6d_to_matrix", 1e-6f, 1e-5f},
    // Up to 54 chained 3x3 products, positions up to ~20 m along a chain. Measured 0.
    {"forward_kinematics", 1e-5f, 1e-5f},
    // Up to 55 weighted 3x4 transforms summed. Measured 0.
    {"skin", 1e-5f, 1e-5f},
    // A minimum of squared distances, then sqrt; distances ~0.01-0.3. Measured 0.
    {"bps_encode", 1e-6f, 1e-5f},
    // Horn's method with a fixed-sweep Jacobi eigensolver on 3 mm marker noise. Measured 1.5e-8.
    {"object_motion", 1e-5f, 1e-5f},
    // One 3x3 product and one addition. Measured 0.
    {"object_placement", 1e-6f, 1e-6f},
    // 6D decode and re-encode, the yaw of the facing normalized. Measured 2.4e-7.
    {"segment_keyframes", 1e-5f, 1e-5f},
    // One yaw rotation of each root and translation. Measured 4.8e-7.
    {"segment_to_canonical", 1e-5f, 1e-5f},
    // Leg and arm IK through acos and sqrt, a plan over a grid; the summary holds angles in
    // degrees, the plan held rows. Measured 1.2e-3 on a 20 degree residual angle (acos near
    // cos 20°: 0.55 of the bound) and 3.4e-5 in a rotation: the bounds the chained refine
    // test had before this table.
    {"refine_pose", 1e-4f, 1e-4f},
    // The wrist's carried rotation projected through a quaternion, positions ~1 m. Measured 6e-8.
    {"attach_object", 1e-5f, 1e-5f},
};

const Tolerance& tolerance_of(std::string_view op) {
  for (const Tolerance& t : kTolerances) {
    if (t.op == op) return t;
  }
  throw Error("op_parity_test: no tolerance for op '" + std::string(op) + "'");
}

// Output elements the op should not write start as this; no op computes it from these inputs.
constexpr float kUnwritten = -7.25f;
// Row padding of inputs: a kernel that reads past a row's end gets a wrong result, not a quiet one.
constexpr float kPadding = 1.0e6f;

// One output of a case as one backend left it.
struct OpOutput {
  std::string name;
  std::vector<float> values;
  uint64_t row_elements = 1;             // to name the row and column of an element
  std::vector<uint32_t> untouched_rows;  // rows no piece covers: the op must leave them as `before`
  std::vector<float> before;
};
using OpOutputs = std::vector<OpOutput>;

// A row of the table: the Backend op, the case's shape in a few words (with `op`, the test's
// name), and the function that builds the params and the random inputs (a fixed seed, so the
// same on both backends), runs the op on a backend and reads its outputs back.
struct OpCase {
  std::string op;
  std::string shape;
  std::function<OpOutputs(Backend&)> run;
  LinearVariant linear_variant = LinearVariant::automatic;  // the Vulkan backend's linear kernel
};

void PrintTo(const OpCase& c, std::ostream* os) { *os << c.op << " " << c.shape; }

// ---- Inputs

using Rng = std::mt19937;

std::vector<float> uniform(Rng& rng, uint64_t count, float lo = -1.0f, float hi = 1.0f) {
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> values(count);
  for (float& v : values) v = u(rng);
  return values;
}

// `rows` rows of `used` random values, padded with kPadding to `stride`.
std::vector<float> padded_rows(Rng& rng, uint64_t rows, uint64_t used, uint64_t stride) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> values(rows * stride, kPadding);
  for (uint64_t r = 0; r < rows; ++r) {
    for (uint64_t c = 0; c < used; ++c) values[r * stride + c] = u(rng);
  }
  return values;
}

// A rotation by up to `max_angle` radians about a random axis.
Matrix3 random_rotation(Rng& rng, float max_angle) {
  std::normal_distribution<float> n;
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  AxisAngle axis{n(rng), n(rng), n(rng)};
  const float scale = max_angle * u(rng) / std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  for (float& a : axis) a *= scale;
  return rotation_from_axis_angle(axis);
}

void append(std::vector<float>& out, std::span<const float> values) {
  out.insert(out.end(), values.begin(), values.end());
}

std::vector<float> random_rotations(Rng& rng, uint64_t count, float max_angle) {
  std::vector<float> out;
  for (uint64_t i = 0; i < count; ++i) append(out, random_rotation(rng, max_angle));
  return out;
}

// The 6D of a rotation as a network outputs it: scaled and a little off orthonormal, but far
// from the parallel halves where Gram-Schmidt turns rounding into large differences.
std::array<float, 6> network_6d(Rng& rng, const Matrix3& r) {
  std::uniform_real_distribution<float> scale(0.5f, 2.0f), noise(-0.1f, 0.1f);
  std::array<float, 6> six = rot6d_from_rotation(r);
  const float s = scale(rng);
  for (float& v : six) v = s * (v + noise(rng));
  return six;
}

// The rows of [0, rows) that no piece covers.
std::vector<uint32_t> rows_no_piece_covers(std::span<const FramePiece> pieces, uint32_t rows) {
  std::vector<bool> covered(rows, false);
  for (const FramePiece& p : pieces) std::fill_n(covered.begin() + p.first_row, p.rows, true);
  std::vector<uint32_t> untouched;
  for (uint32_t r = 0; r < rows; ++r) {
    if (!covered[r]) untouched.push_back(r);
  }
  return untouched;
}

// The tensors of one case on one backend, and the outputs it reads back.
class CaseRun {
 public:
  explicit CaseRun(Backend& backend) : backend_(backend) {}
  Tensor input(std::span<const float> values) { return upload_to(backend_, values); }
  // uint32 words travel bit for bit (joint ids).
  Tensor words(std::span<const uint32_t> words) {
    std::vector<float> floats(words.size());
    std::memcpy(floats.data(), words.data(), words.size_bytes());
    return input(floats);
  }
  Tensor output(uint64_t elements) { return input(std::vector<float>(elements, kUnwritten)); }
  // `before`: what the untouched rows held (empty: kUnwritten, an output()).
  void read(std::string name, const Tensor& tensor, uint64_t row_elements, std::vector<uint32_t> untouched_rows = {},
            std::vector<float> before = {}) {
    std::vector<float> values = download_from(backend_, tensor);
    if (before.empty() && !untouched_rows.empty()) before.assign(values.size(), kUnwritten);
    outputs_.push_back(
        {std::move(name), std::move(values), row_elements, std::move(untouched_rows), std::move(before)});
  }
  OpOutputs take() { return std::move(outputs_); }

 private:
  Backend& backend_;
  OpOutputs outputs_;
};

// ---- linear: runtime/ops/linear/linear_check.hpp's inputs (padding 1e6) and run.

OpOutputs run_linear_case(Backend& backend, const LinearParams& p, bool residual_in_y) {
  const runtime::LinearInputs inputs = runtime::random_linear_inputs(p, 42);
  return {{"y", runtime::run_linear(backend, p, inputs, residual_in_y), resolve_linear_layout(p).y_row_stride, {}, {}}};
}

LinearParams linear_shape(uint32_t batch, uint32_t rows, uint32_t in, uint32_t out) {
  LinearParams p;
  p.batch = batch, p.rows = rows, p.in_features = in, p.out_features = out;
  return p;
}

void add_linear_cases(std::vector<OpCase>& table) {
  struct Shape {
    std::string name;
    LinearParams params;
    bool residual_in_y = false;
  };
  std::vector<Shape> shapes;
  // Odd shapes, shared weights (folded into one GEMM over batch * rows).
  shapes.push_back({"1x1x1", linear_shape(1, 1, 1, 1)});
  shapes.push_back({"7x7x7", linear_shape(1, 7, 7, 7)});
  shapes.push_back({"63x513x7", linear_shape(1, 63, 513, 7)});
  shapes.push_back({"333x63x513", linear_shape(1, 333, 63, 513)});
  shapes.push_back({"3x7rows_shared_1x333", linear_shape(3, 7, 1, 333)});
  shapes.push_back({"513x33x63_no_bias", linear_shape(1, 513, 33, 63)});
  shapes.back().params.has_bias = false;
  // Per-item weights (the INR) and per-item bias, each with one of the smooth activations
  // (lavapipe's exp and tanh against glibc's). The others: none above, relu in
  // inr_like_padded_vec4, leaky_relu in the residual cases; all are push constants, no pipeline
  // of their own, so each shape runs one instead of a sweep of six.
  for (auto [batch, rows, in, out, act] : {std::tuple{5u, 7u, 63u, 33u, Activation::sigmoid},
                                           {3u, 33u, 1u, 7u, Activation::tanh},
                                           {2u, 1u, 333u, 65u, Activation::softplus}}) {
    LinearParams p = linear_shape(batch, rows, in, out);
    p.per_item_weights = p.per_item_bias = true;
    p.activation = act;
    shapes.push_back({"per_item_" + std::to_string(batch) + "x" + std::to_string(rows) + "x" + std::to_string(in) +
                          "x" + std::to_string(out) + "_" + to_string(act),
                      p});
  }
  {
    LinearParams p = linear_shape(4, 9, 20, 12);
    p.per_item_weights = true;  // shared bias
    shapes.push_back({"per_item_weights_shared_bias", p});
  }
  // Residuals, with scale, and in place (residual is y).
  for (auto mode : {ResidualMode::after_activation, ResidualMode::before_activation}) {
    LinearParams p = linear_shape(3, 17, 29, 35);
    p.per_item_weights = true;
    p.activation = Activation::leaky_relu;
    p.residual = mode;
    p.residual_scale = mode == ResidualMode::after_activation ? 0.1f : 1.0f;
    shapes.push_back({"residual_" + to_string(mode), p});
    shapes.push_back({"residual_in_place_" + to_string(mode), p, true});
  }
  // Padded rows: X and W strides multiples of 4 (the vec4 path) with K % 4 != 0, and a padded
  // y whose padding must stay untouched.
  {
    LinearParams p = linear_shape(3, 64, 273, 256);
    p.per_item_weights = p.per_item_bias = true;
    p.activation = Activation::relu;
    p.x_row_stride = p.w_row_stride = 276;
    shapes.push_back({"inr_like_padded_vec4", p});
  }
  {
    LinearParams p = linear_shape(2, 13, 8, 9);
    p.x_row_stride = 12, p.w_row_stride = 8, p.y_row_stride = 11;
    p.per_item_weights = true;
    shapes.push_back({"padded_y_and_x", p});
  }
  {
    LinearParams p = linear_shape(1, 5, 6, 3);
    p.x_row_stride = 7, p.w_row_stride = 9;  // strides that are not multiples of 4: scalar path
    shapes.push_back({"odd_strides_scalar_path", p});
  }
  // Both kernels: lavapipe's default (register tiles) and the GPUs' (shared-memory tiles).
  for (auto variant : {LinearVariant::register_tile, LinearVariant::shared_tile}) {
    for (const Shape& s : shapes) {
      table.push_back({"linear", to_string(variant) + "_" + s.name,
                       [p = s.params, in_y = s.residual_in_y](Backend& b) { return run_linear_case(b, p, in_y); },
                       variant});
    }
  }
}

// ---- fmm_synthesize

OpOutputs run_fmm(Backend& backend, const FmmParams& p) {
  Rng rng(3);
  CaseRun run(backend);
  const Tensor connector = run.input(uniform(rng, uint64_t{p.sequences} * p.connector_stride));
  const Tensor w_shared = run.input(uniform(rng, uint64_t{p.out_features} * p.in_features));
  const Tensor b_shared = run.input(uniform(rng, p.out_features));
  Tensor weight = run.output(uint64_t{p.sequences} * p.out_features * p.w_row_stride);
  Tensor bias = run.output(uint64_t{p.sequences} * p.out_features);
  backend.fmm_synthesize(p, {&connector, &w_shared, &b_shared, &weight, &bias});
  run.read("weight", weight, p.w_row_stride);
  run.read("bias", bias, p.out_features);
  return run.take();
}

void add_fmm_cases(std::vector<OpCase>& table) {
  auto add = [&](std::string shape, FmmParams p) {
    table.push_back({"fmm_synthesize", std::move(shape), [p](Backend& b) { return run_fmm(b, p); }});
  };
  // {sequences, out, in, w_row_stride, rank, connector_stride, a_offset, b_offset, db_offset}
  add("one_sequence_1x1_rank1", {1, 1, 1, 1, 1, 3, 0, 1, 2});
  // The fixture model's first layer: A, B, db back to back, two spare columns.
  add("3_sequences_16x9_rank2_stride12", {3, 16, 9, 12, 2, 68, 0, 32, 50});
  // Odd sizes, the parts in the other order (db, B, A) with gaps between them.
  add("5_sequences_37x45_rank3_offsets_reversed", {5, 37, 45, 48, 3, 300, 180, 40, 1});
  // Rows far longer than the inputs (padding zeroed).
  add("4_sequences_5x3_rank4_stride16", {4, 5, 3, 16, 4, 64, 3, 30, 50});
  // The demo model's output layer: 341 outputs from 64 + 17 inputs, rank 4.
  add("2_sequences_341x81_rank4_demo_output", {2, 341, 81, 84, 4, 2029, 0, 1364, 1688});
}

// ---- inr_layer

struct InrLayerCase {
  std::vector<FramePiece> pieces;
  uint32_t rows, sequences, out, x_features, frequencies, x_stride, w_stride, y_stride;
  Activation activation;
};

// τ in [0, 1] with both ends and the middle exactly, then random.
std::vector<float> random_tau(Rng& rng, uint32_t rows) {
  std::vector<float> tau = uniform(rng, rows, 0.0f, 1.0f);
  const float exact[] = {0.0f, 1.0f, 0.5f};
  for (uint32_t i = 0; i < std::min<uint32_t>(rows, 3); ++i) tau[i] = exact[i];
  return tau;
}

OpOutputs run_inr_layer(Backend& backend, const InrLayerCase& c) {
  Rng rng(5);
  CaseRun run(backend);
  const uint32_t inputs = c.x_features + 1 + 2 * c.frequencies;
  const Tensor x = run.input(padded_rows(rng, c.rows, c.x_features, std::max(c.x_stride, 1u)));
  const Tensor tau = run.input(random_tau(rng, c.rows));
  const Tensor weight = run.input(padded_rows(rng, uint64_t{c.sequences} * c.out, inputs, c.w_stride));
  const Tensor bias = run.input(uniform(rng, uint64_t{c.sequences} * c.out));
  Tensor y = run.output(uint64_t{c.rows} * c.y_stride);
  InrLayerParams p;
  p.pieces = c.pieces, p.rows = c.rows, p.sequences = c.sequences, p.out_features = c.out;
  p.x_features = c.x_features, p.time_frequencies = c.frequencies;
  p.x_row_stride = c.x_stride, p.w_row_stride = c.w_stride, p.y_row_stride = c.y_stride;
  p.activation = c.activation;
  backend.inr_layer(p, {c.x_features > 0 ? &x : nullptr, &tau, &weight, &bias, &y});
  run.read("y", y, c.y_stride, rows_no_piece_covers(c.pieces, c.rows));
  return run.take();
}

void add_inr_layer_cases(std::vector<OpCase>& table) {
  auto add = [&](std::string shape, InrLayerCase c) {
    table.push_back({"inr_layer", std::move(shape), [c](Backend& b) { return run_inr_layer(b, c); }});
  };
  // A first layer (γ(τ) alone, K = 0: τ only) on one row.
  add("first_layer_one_row_k0", {{{0, 0, 1}}, 1, 1, 1, 0, 0, 0, 4, 1, Activation::relu});
  // The fixture model's hidden and output layers: 3 pieces of 16 rows, K = 4.
  add("3_pieces_of_16_x16_k4",
      {{{0, 0, 16}, {1, 16, 16}, {2, 32, 16}}, 48, 3, 16, 16, 4, 16, 28, 16, Activation::relu});
  add("output_layer_341_no_activation",
      {{{0, 0, 16}, {1, 16, 16}, {2, 32, 16}}, 48, 3, 341, 16, 4, 16, 28, 344, Activation::none});
  // Ragged pieces out of row order, one sequence twice, uncovered rows; K = 8 (phases up to
  // 2^7 π τ); 37 outputs (not a multiple of the tile), every stride longer than its row.
  add("ragged_uncovered_rows_x28_k8_out37",
      {{{2, 0, 40}, {0, 43, 1}, {3, 45, 33}, {2, 79, 1}}, 80, 4, 37, 28, 8, 32, 52, 41, Activation::relu});
  // The demo model's first layer over one piece of 129 rows (five row tiles, the last of one row).
  add("first_layer_129_rows_k8_out64", {{{0, 0, 129}}, 129, 1, 64, 0, 8, 0, 20, 64, Activation::relu});
}

// ---- inr_output

struct InrOutputCase {
  std::vector<FramePiece> pieces;
  uint32_t rows, sequences, joints, y_stride, contacts;
  float blend_tau;
};

OpOutputs run_inr_output(Backend& backend, const InrOutputCase& c) {
  Rng rng(6);
  CaseRun run(backend);
  // Keyframes and network rotations within ~1 rad of each other: slerp is far from its
  // antipodal switch, where rounding would pick either way.
  std::vector<float> keys, key_translations = uniform(rng, uint64_t{c.sequences} * 6, -2.0f, 2.0f);
  std::vector<Matrix3> start(uint64_t{c.sequences} * c.joints);
  for (uint32_t s = 0; s < c.sequences; ++s) {
    std::vector<float> end;
    for (uint32_t j = 0; j < c.joints; ++j) {
      Matrix3& r = start[uint64_t{s} * c.joints + j];
      r = random_rotation(rng, 3.0f);
      append(keys, r);
      append(end, runtime::multiply(r, random_rotation(rng, 0.5f)));
    }
    append(keys, end);
  }
  std::vector<float> y = padded_rows(rng, c.rows, 6ull * c.joints + 3 + c.contacts, c.y_stride);
  std::vector<uint32_t> sequence_of(c.rows, 0);
  for (const FramePiece& p : c.pieces) std::fill_n(sequence_of.begin() + p.first_row, p.rows, p.sequence);
  for (uint32_t row = 0; row < c.rows; ++row) {
    for (uint32_t j = 0; j < c.joints; ++j) {
      const Matrix3 near =
          runtime::multiply(start[uint64_t{sequence_of[row]} * c.joints + j], random_rotation(rng, 0.5f));
      const auto six = network_6d(rng, near);
      std::copy(six.begin(), six.end(), y.begin() + uint64_t{row} * c.y_stride + 6 * j);
    }
  }
  std::vector<float> tau = random_tau(rng, c.rows);
  for (const FramePiece& p : c.pieces) {  // each piece's τ from 0 to 1 through both blend zones; one row inside one
    const std::vector<float> piece_tau = p.rows > 1 ? tau_uniform(p.rows) : std::vector<float>{0.3f};
    std::copy(piece_tau.begin(), piece_tau.end(), tau.begin() + p.first_row);
  }
  const Tensor y_t = run.input(y), tau_t = run.input(tau), keys_t = run.input(keys),
               key_t = run.input(key_translations);
  Tensor rotations = run.output(uint64_t{c.rows} * c.joints * 9), translations = run.output(uint64_t{c.rows} * 3);
  Tensor contacts = run.output(std::max(uint64_t{c.rows} * c.contacts, uint64_t{1}));
  InrOutputParams p;
  p.pieces = c.pieces, p.rows = c.rows, p.sequences = c.sequences, p.joints = c.joints;
  p.y_row_stride = c.y_stride, p.contact_count = c.contacts, p.blend_tau = c.blend_tau;
  backend.inr_output(p,
                     {&y_t, &tau_t, &keys_t, &key_t, &rotations, &translations, c.contacts > 0 ? &contacts : nullptr});
  const std::vector<uint32_t> untouched = rows_no_piece_covers(c.pieces, c.rows);
  run.read("rotations", rotations, 9ull * c.joints, untouched);
  run.read("translations", translations, 3, untouched);
  if (c.contacts > 0) run.read("contacts", contacts, c.contacts, untouched);
  return run.take();
}

void add_inr_output_cases(std::vector<OpCase>& table) {
  auto add = [&](std::string shape, InrOutputCase c) {
    table.push_back({"inr_output", std::move(shape), [c](Backend& b) { return run_inr_output(b, c); }});
  };
  // The model's layout (55 joints, 8 contacts, rows padded to 344), ragged with uncovered rows.
  add("55_joints_8_contacts_ragged", {{{1, 0, 20}, {0, 22, 1}, {2, 25, 33}}, 60, 3, 55, 344, 8, 5.0f / 63.0f});
  // One joint, no contact head, one row, the widest blend zone.
  add("one_joint_no_contacts_one_row", {{{0, 0, 1}}, 1, 1, 1, 9, 0, 0.5f});
  // One piece of 130 rows (over two workgroups), rows far longer than the outputs.
  add("3_joints_130_rows_stride40", {{{0, 0, 130}}, 130, 1, 3, 40, 2, 0.25f});
}

// ---- rot6d_to_matrix

OpOutputs run_rot6d(Backend& backend, uint32_t count) {
  Rng rng(7);
  CaseRun run(backend);
  std::vector<float> six;
  for (uint32_t i = 0; i < count; ++i) append(six, network_6d(rng, random_rotation(rng, 3.1f)));
  const Tensor in = run.input(six);
  Tensor matrices = run.output(uint64_t{count} * 9);
  backend.rot6d_to_matrix({count}, {&in, &matrices});
  run.read("matrices", matrices, 9);
  return run.take();
}

void add_rot6d_cases(std::vector<OpCase>& table) {
  // One; exactly one workgroup (64); many, not a multiple of it.
  for (uint32_t count : {1u, 64u, 1001u}) {
    table.push_back({"rot6d_to_matrix", std::to_string(count), [count](Backend& b) { return run_rot6d(b, count); }});
  }
}

// ---- forward_kinematics

struct FkCase {
  std::vector<FramePiece> pieces;
  uint32_t rows, sequences;
  bool pose_features;
  bool chain;  // parents[j] = j - 1: one 55-joint chain instead of SMPL-X's tree
};

OpOutputs run_fk(Backend& backend, const FkCase& c) {
  Rng rng(8);
  CaseRun run(backend);
  std::vector<int32_t> parents(kSmplxParents.begin(), kSmplxParents.end());
  if (c.chain) std::iota(parents.begin(), parents.end(), -1);
  // Chained joints bend less, so that the chain's end stays within a few metres.
  const Tensor rotations = run.input(random_rotations(rng, uint64_t{c.rows} * kBodyJoints, c.chain ? 0.3f : 1.5f));
  const Tensor translations = run.input(uniform(rng, uint64_t{c.rows} * 3));
  const Tensor rest = run.input(uniform(rng, uint64_t{c.sequences} * kBodyJoints * 3, -0.5f, 0.5f));
  Tensor joints = run.output(uint64_t{c.rows} * kBodyJoints * 3);
  Tensor transforms = run.output(uint64_t{c.rows} * kBodyJoints * 12);
  Tensor features = run.output(uint64_t{c.rows} * kPoseFeatures);
  backend.forward_kinematics(
      {c.pieces, c.rows, c.sequences, parents, c.pose_features},
      {&rotations, &translations, &rest, &joints, &transforms, c.pose_features ? &features : nullptr});
  const std::vector<uint32_t> untouched = rows_no_piece_covers(c.pieces, c.rows);
  run.read("joints", joints, kBodyJoints * 3, untouched);
  run.read("transforms", transforms, kBodyJoints * 12, untouched);
  if (c.pose_features) run.read("pose_features", features, kPoseFeatures, untouched);
  return run.take();
}

// Four sequences over 37 rows, out of order, one piece of one row; rows 7, 8, 23 and 36 uncovered.
const std::vector<FramePiece> kRaggedBodyPieces = {{3, 0, 7}, {0, 9, 13}, {2, 22, 1}, {1, 24, 12}};

void add_fk_cases(std::vector<OpCase>& table) {
  auto add = [&](std::string shape, FkCase c) {
    table.push_back({"forward_kinematics", std::move(shape), [c](Backend& b) { return run_fk(b, c); }});
  };
  add("one_row_pose_features", {{{0, 0, 1}}, 1, 1, true, false});
  add("ragged_4_sequences_uncovered_rows", {kRaggedBodyPieces, 37, 4, true, false});
  add("130_rows_one_piece_no_pose_features", {{{0, 0, 130}}, 130, 1, false, false});
  add("55_joint_chain", {{{1, 0, 3}, {0, 3, 2}}, 5, 2, true, true});
}

// ---- skin

struct SkinCase {
  std::vector<FramePiece> pieces;
  uint32_t rows, sequences, vertices, influences;
  bool pose_offsets;
};

OpOutputs run_skin(Backend& backend, const SkinCase& c) {
  Rng rng(9);
  CaseRun run(backend);
  // Distinct joints per vertex; every third vertex's last weight 0 (the padding of shorter lists).
  std::vector<uint32_t> ids;
  std::vector<float> weights;
  std::vector<uint32_t> all(kBodyJoints);
  std::iota(all.begin(), all.end(), 0u);
  for (uint32_t v = 0; v < c.vertices; ++v) {
    std::shuffle(all.begin(), all.end(), rng);
    std::vector<float> w = uniform(rng, c.influences, 0.1f, 1.0f);
    if (c.influences > 1 && v % 3 == 0) w.back() = 0.0f;
    const float sum = std::accumulate(w.begin(), w.end(), 0.0f);
    for (uint32_t i = 0; i < c.influences; ++i) ids.push_back(all[i]), weights.push_back(w[i] / sum);
  }
  std::vector<float> transforms;  // [R | t] per joint
  for (uint64_t i = 0; i < uint64_t{c.rows} * kBodyJoints; ++i) {
    const Matrix3 r = random_rotation(rng, 1.5f);
    const std::vector<float> t = uniform(rng, 3);
    for (int row = 0; row < 3; ++row) {
      transforms.insert(transforms.end(), {r[3 * row], r[3 * row + 1], r[3 * row + 2], t[row]});
    }
  }
  const Tensor shaped = run.input(uniform(rng, uint64_t{c.sequences} * c.vertices * 3, -0.6f, 0.6f));
  const Tensor joints_t = run.words(ids), weights_t = run.input(weights), transforms_t = run.input(transforms);
  const Tensor offsets = run.input(uniform(rng, uint64_t{c.rows} * c.vertices * 3, -0.01f, 0.01f));
  Tensor posed = run.output(uint64_t{c.rows} * c.vertices * 3);
  backend.skin({c.pieces, c.rows, c.sequences, c.vertices, c.influences, c.pose_offsets},
               {&shaped, &joints_t, &weights_t, c.pose_offsets ? &offsets : nullptr, &transforms_t, &posed});
  run.read("posed", posed, 3ull * c.vertices, rows_no_piece_covers(c.pieces, c.rows));
  return run.take();
}

void add_skin_cases(std::vector<OpCase>& table) {
  auto add = [&](std::string shape, SkinCase c) {
    table.push_back({"skin", std::move(shape), [c](Backend& b) { return run_skin(b, c); }});
  };
  add("one_vertex_one_influence_one_row", {{{0, 0, 1}}, 1, 1, 1, 1, false});
  add("ragged_301_vertices_6_influences_pose_offsets", {kRaggedBodyPieces, 37, 4, 301, 6, true});
  add("7_vertices_all_55_influences", {{{1, 0, 1}, {0, 2, 1}}, 3, 2, 7, 55, false});
  add("65_vertices_70_rows_one_piece", {{{0, 0, 70}}, 70, 1, 65, 4, true});
}

// ---- bps_encode

Matrix3 uniform_rotation(Rng& rng) { return random_rotation(rng, 3.14159265f); }

OpOutputs run_bps(Backend& backend, const BpsParams& p) {
  Rng rng(10);
  CaseRun run(backend);
  std::vector<float> rotations;
  for (uint32_t r = 0; r < p.requests; ++r) append(rotations, uniform_rotation(rng));
  // An object cloud of ~10 cm and a basis of ~12 cm around it, as the goal net's.
  const Tensor points = run.input(uniform(rng, uint64_t{p.requests} * p.points * 3, -0.1f, 0.1f));
  const Tensor rotations_t = run.input(rotations);
  const Tensor basis = run.input(uniform(rng, uint64_t{p.basis_points} * 3, -0.12f, 0.12f));
  Tensor out = run.output(uint64_t{p.requests} * p.out_row_stride);
  backend.bps_encode(p, {&points, &rotations_t, &basis, &out});
  run.read("out", out, p.out_row_stride);
  return run.take();
}

void add_bps_cases(std::vector<OpCase>& table) {
  auto add = [&](std::string shape, BpsParams p) {
    table.push_back({"bps_encode", std::move(shape), [p](Backend& b) { return run_bps(b, p); }});
  };
  // {requests, points, basis_points, out_row_stride, out_column}
  add("one_request_one_point_one_basis_point", {1, 1, 1, 1, 0});
  // The goal net's 1024 basis points, written at column 3 of rows of 1030.
  add("3_requests_301_points_1024_basis", {3, 301, 1024, 1030, 3});
  add("2_requests_37_points_65_basis_column7_stride80", {2, 37, 65, 80, 7});
}

// ---- object_motion

// Six markers (palm, fingertips) of a right hand, in metres.
constexpr float kHand[18] = {0.00f, 0.00f,  0.00f, 0.04f, -0.02f, 0.06f,  0.09f, -0.01f, 0.02f,
                             0.10f, -0.01f, 0.00f, 0.09f, -0.01f, -0.02f, 0.07f, -0.01f, -0.04f};

struct ObjectMotionCase {
  std::vector<FramePiece> pieces;
  uint32_t rows, sequences, marker_stride;
};

OpOutputs run_object_motion(Backend& backend, const ObjectMotionCase& c) {
  Rng rng(11);
  CaseRun run(backend);
  std::normal_distribution<float> noise(0.0f, 0.003f);
  // Every row the hand turned anyhow and 3 mm of noise on each marker (the markers after the
  // first six repeat them).
  std::vector<float> markers(uint64_t{c.rows} * c.marker_stride * 3);
  for (uint32_t row = 0; row < c.rows; ++row) {
    const Matrix3 r = uniform_rotation(rng);
    for (uint32_t i = 0; i < c.marker_stride; ++i) {
      const float* m = &kHand[3 * (i % 6)];
      for (int k = 0; k < 3; ++k) {
        markers[(uint64_t{row} * c.marker_stride + i) * 3 + static_cast<uint64_t>(k)] =
            r[3 * k] * m[0] + r[3 * k + 1] * m[1] + r[3 * k + 2] * m[2] + noise(rng);
      }
    }
  }
  std::vector<float> touch;
  for (uint32_t s = 0; s < c.sequences; ++s) {
    append(touch, uniform_rotation(rng));
    append(touch, uniform(rng, 3, -0.1f, 0.1f));
  }
  const Tensor markers_t = run.input(markers), touch_t = run.input(touch);
  Tensor rotations = run.output(uint64_t{c.rows} * 9), translations = run.output(uint64_t{c.rows} * 3);
  backend.object_motion({c.pieces, c.rows, c.sequences, c.marker_stride},
                        {&markers_t, &touch_t, &rotations, &translations});
  const std::vector<uint32_t> untouched = rows_no_piece_covers(c.pieces, c.rows);
  run.read("rotations", rotations, 9, untouched);
  run.read("translations", translations, 3, untouched);
  return run.take();
}

void add_object_motion_cases(std::vector<OpCase>& table) {
  auto add = [&](std::string shape, ObjectMotionCase c) {
    table.push_back({"object_motion", std::move(shape), [c](Backend& b) { return run_object_motion(b, c); }});
  };
  // The marker rows of a body (14 markers), three ragged pieces, rows 10, 11, 13, 14 uncovered.
  add("ragged_3_pieces_marker_stride14", {{{2, 0, 10}, {0, 12, 1}, {1, 15, 14}}, 29, 3, 14});
  // The touch frame alone.
  add("touch_frame_only", {{{0, 0, 1}}, 1, 1, 6});
  add("70_rows_one_piece_marker_stride6", {{{0, 0, 70}}, 70, 1, 6});
}

// ---- object_placement, segment_keyframes, segment_to_canonical (the request glue)

// A 6D pose as a network gives one: yaw anywhere, tilt under ~1.4 rad, so the facing projects
// onto the ground well away from zero length.
std::vector<float> random_pose_6d(Rng& rng, uint32_t joints) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> out;
  for (uint32_t j = 0; j < joints; ++j) {
    const Matrix3 r = rotation_from_axis_angle({u(rng), 3.0f * u(rng), u(rng)});
    out.insert(out.end(), r.begin(), r.begin() + 6);
  }
  return out;
}

OpOutputs run_object_placement(Backend& backend, const ObjectPlacementParams& p) {
  Rng rng(12);
  CaseRun run(backend);
  std::vector<float> sampler = padded_rows(rng, p.requests, 3, p.sampler_row_stride), initial;
  for (uint32_t r = 0; r < p.requests; ++r) {
    const std::vector<float> six = random_pose_6d(rng, 1);
    std::copy(six.begin(), six.end(), sampler.begin() + uint64_t{r} * p.sampler_row_stride + 3);
    append(initial, uniform_rotation(rng));
    append(initial, uniform(rng, 3));
  }
  const Tensor sampler_t = run.input(sampler), initial_t = run.input(initial);
  Tensor goal_input = run.output(2ull * p.requests * p.goal_row_stride);
  Tensor bps_rotations = run.output(2ull * p.requests * 9);
  backend.object_placement(p, {&sampler_t, &initial_t, &goal_input, &bps_rotations});
  // The touch rows [0, N) are not this op's.
  std::vector<uint32_t> touch_rows(p.requests);
  std::iota(touch_rows.begin(), touch_rows.end(), 0u);
  run.read("goal_input", goal_input, p.goal_row_stride, touch_rows);
  run.read("bps_rotations", bps_rotations, 9, touch_rows);
  return run.take();
}

OpOutputs run_segment_keyframes(Backend& backend, const SegmentKeyframesParams& p) {
  Rng rng(13);
  CaseRun run(backend);
  const uint32_t pose = 6 * p.joints;
  std::vector<float> goal_out = padded_rows(rng, 2ull * p.requests, pose + 3, p.goal_row_stride), start, rest;
  for (uint32_t row = 0; row < 2 * p.requests; ++row) {
    const std::vector<float> six = random_pose_6d(rng, p.joints);
    std::copy(six.begin(), six.end(), goal_out.begin() + uint64_t{row} * p.goal_row_stride);
  }
  for (uint32_t r = 0; r < p.requests; ++r) {
    append(start, random_pose_6d(rng, p.joints));
    append(start, uniform(rng, 3, -2.0f, 2.0f));
    append(rest, uniform(rng, 3ull * p.joints, -0.2f, 0.2f));
  }
  const Tensor goal_t = run.input(goal_out), start_t = run.input(start), rest_t = run.input(rest);
  const uint64_t segments = 2ull * p.requests;
  Tensor x_h = run.output(segments * (2 * pose + 3)), keys = run.output(segments * 2 * p.joints * 9);
  Tensor key_translations = run.output(segments * 6), frames = run.output(segments * 4);
  backend.segment_keyframes(p, {&goal_t, &start_t, &rest_t, &x_h, &keys, &key_translations, &frames});
  run.read("x_h", x_h, 2 * pose + 3);
  run.read("key_rotations", keys, 2ull * p.joints * 9);
  run.read("key_translations", key_translations, 6);
  run.read("frames", frames, 4);
  return run.take();
}

struct CanonicalCase {
  std::vector<FramePiece> pieces;  // sequence: a segment in [0, 2 requests)
  uint32_t rows, requests, joints;
};

OpOutputs run_segment_to_canonical(Backend& backend, const CanonicalCase& c) {
  Rng rng(14);
  CaseRun run(backend);
  std::uniform_real_distribution<float> yaw(-3.14159265f, 3.14159265f);
  std::vector<float> frames;
  for (uint32_t s = 0; s < 2 * c.requests; ++s) {
    const float psi = yaw(rng);
    frames.insert(frames.end(), {std::cos(psi), std::sin(psi)});
    append(frames, uniform(rng, 2, -2.0f, 2.0f));
  }
  const std::vector<float> rotations = random_rotations(rng, uint64_t{c.rows} * c.joints, 3.0f);
  const std::vector<float> translations = uniform(rng, uint64_t{c.rows} * 3, -2.0f, 2.0f);
  const Tensor frames_t = run.input(frames);
  const Tensor rest = run.input(uniform(rng, uint64_t{c.requests} * c.joints * 3, -0.2f, 0.2f));
  Tensor rotations_t = run.input(rotations), translations_t = run.input(translations);
  backend.segment_to_canonical({c.pieces, c.rows, c.requests, c.joints},
                               {&frames_t, &rest, &rotations_t, &translations_t});
  // In place: rows no piece covers keep their inputs.
  const std::vector<uint32_t> untouched = rows_no_piece_covers(c.pieces, c.rows);
  run.read("rotations", rotations_t, 9ull * c.joints, untouched, rotations);
  run.read("translations", translations_t, 3, untouched, translations);
  return run.take();
}

void add_request_cases(std::vector<OpCase>& table) {
  auto placement = [&](std::string shape, ObjectPlacementParams p) {
    table.push_back({"object_placement", std::move(shape), [p](Backend& b) { return run_object_placement(b, p); }});
  };
  // {requests, sampler_row_stride, goal_row_stride, goal_t_column}
  placement("one_request_minimal_strides", {1, 9, 3, 0});
  placement("3_requests_padded_rows", {3, 10, 338, 4});
  placement("67_requests_over_a_workgroup", {67, 12, 40, 37});

  auto keyframes = [&](std::string shape, SegmentKeyframesParams p) {
    table.push_back({"segment_keyframes", std::move(shape), [p](Backend& b) { return run_segment_keyframes(b, p); }});
  };
  // {requests, joints, goal_row_stride}
  keyframes("one_request_55_joints_dense", {1, 55, 333});
  keyframes("3_requests_padded_goal_rows", {3, 55, 338});
  keyframes("67_requests_134_segments", {67, 55, 333});
  keyframes("2_requests_one_joint", {2, 1, 9});

  auto canonical = [&](std::string shape, CanonicalCase c) {
    table.push_back(
        {"segment_to_canonical", std::move(shape), [c](Backend& b) { return run_segment_to_canonical(b, c); }});
  };
  canonical("one_row_one_request", {{{0, 0, 1}}, 1, 1, 55});
  // Out of order, one segment twice, rows 9, 11, 32, 38 and 39 uncovered.
  canonical("ragged_3_requests_uncovered_rows", {{{5, 0, 9}, {0, 10, 1}, {3, 12, 20}, {5, 33, 5}}, 40, 3, 55});
  {
    // 134 segments of one row each, and one piece of 130 rows (over two workgroups).
    CanonicalCase c{{}, 264, 67, 2};
    for (uint32_t s = 0; s < 134; ++s) c.pieces.push_back({s, s, 1});
    c.pieces.push_back({70, 134, 130});
    canonical("67_requests_134_pieces_and_130_rows", c);
  }
}

// ---- refine_pose, attach_object: stage 5 on the walking scene of tests/refine_scene.hpp

// Ragged pieces: a long walk, one frame of approach, no manipulation, one of manipulation.
const std::vector<std::pair<uint32_t, uint32_t>> kSceneShape = {{45, 30}, {1, 17}, {23, 0}, {9, 1}};

struct RefineCase {
  std::vector<std::pair<uint32_t, uint32_t>> shape;
  RefineSettings settings;
  bool object_points = true;
  uint32_t extra_markers = 0, sampler_stride = 9;  // strides longer than the rows
};

// `values` in rows of `used`, each padded with kPadding to `stride`.
std::vector<float> restride(const std::vector<float>& values, uint64_t used, uint64_t stride) {
  std::vector<float> out;
  for (uint64_t r = 0; r < values.size() / used; ++r) {
    out.insert(out.end(), values.begin() + static_cast<std::ptrdiff_t>(r * used),
               values.begin() + static_cast<std::ptrdiff_t>((r + 1) * used));
    out.insert(out.end(), stride - used, kPadding);
  }
  return out;
}

OpOutputs run_refine_pose(Backend& backend, const RefineCase& c) {
  const RefineScene s = make_refine_scene(c.shape);
  CaseRun run(backend);
  const uint32_t marker_stride = s.marker_stride + c.extra_markers;
  const Tensor joints = run.input(s.joints), transforms = run.input(s.transforms);
  const Tensor markers = run.input(restride(s.markers, 3ull * s.marker_stride, 3ull * marker_stride));
  const Tensor contacts = run.input(s.contacts), time = run.input(s.time), touch = run.input(s.touch_objects);
  const Tensor sampler = run.input(restride(s.sampler_out, 9, c.sampler_stride)), points = run.input(s.object_points);
  Tensor rotations = run.input(s.rotations), translations = run.input(s.translations);
  Tensor plan = run.output(uint64_t{s.rows} * kRefinePlan),
         summary = run.output(uint64_t{s.sequences} * kRefineSummary);
  const RefinePoseParams params{s.pieces,         s.rows, s.sequences, marker_stride, c.object_points ? s.points : 0u,
                                c.sampler_stride, {},     c.settings};
  backend.refine_pose(params, {&joints, &transforms, &markers, &contacts, &time, &touch, &sampler, &points, &rotations,
                               &translations, &plan, &summary});
  run.read("rotations", rotations, kBodyJoints * 9);
  run.read("translations", translations, 3);
  if (c.settings.feet) run.read("plan", plan, kRefinePlan);  // the feet's plan: untouched without them
  run.read("summary", summary, kRefineSummary);
  return run.take();
}

struct AttachCase {
  std::vector<std::pair<uint32_t, uint32_t>> shape;
  uint32_t wrist = 21;
};

OpOutputs run_attach_object(Backend& backend, const AttachCase& c) {
  const RefineScene s = make_refine_scene(c.shape);
  CaseRun run(backend);
  std::vector<FramePiece> manipulations;
  for (const RefinePiece& p : s.pieces) {
    if (p.manipulation_rows == 0) continue;
    manipulations.push_back({p.sequence, p.first_row + p.approach_rows, p.manipulation_rows});
  }
  const Tensor joints = run.input(s.joints), transforms = run.input(s.transforms), touch = run.input(s.touch_objects);
  Tensor rotations = run.output(uint64_t{s.rows} * 9), translations = run.output(uint64_t{s.rows} * 3);
  backend.attach_object({manipulations, s.rows, s.sequences, c.wrist},
                        {&joints, &transforms, &touch, &rotations, &translations});
  const std::vector<uint32_t> untouched = rows_no_piece_covers(manipulations, s.rows);
  run.read("rotations", rotations, 9, untouched);
  run.read("translations", translations, 3, untouched);
  return run.take();
}

void add_refine_cases(std::vector<OpCase>& table) {
  auto refine = [&](std::string shape, RefineCase c) {
    table.push_back({"refine_pose", std::move(shape), [c](Backend& b) { return run_refine_pose(b, c); }});
  };
  refine("ragged_4_requests", {kSceneShape, {}});
  refine("one_request_padded_markers_and_sampler_rows", {{{3, 2}}, {}, true, 3, 12});
  RefineSettings feet_only, hand_only;
  feet_only.hand = false;
  hand_only.feet = false;
  refine("ragged_4_requests_feet_only", {kSceneShape, feet_only});
  refine("ragged_4_requests_hand_only_no_object_points", {kSceneShape, hand_only, false});

  auto attach = [&](std::string shape, AttachCase c) {
    table.push_back({"attach_object", std::move(shape), [c](Backend& b) { return run_attach_object(b, c); }});
  };
  // Manipulations of 30, 17 and 1 rows between approach and grid rows.
  attach("ragged_manipulations", {kSceneShape});
  attach("left_wrist_70_rows", {{{2, 70}}, 20});
}

std::vector<OpCase> op_cases() {
  std::vector<OpCase> table;
  add_linear_cases(table);
  add_fmm_cases(table);
  add_inr_layer_cases(table);
  add_inr_output_cases(table);
  add_rot6d_cases(table);
  add_fk_cases(table);
  add_skin_cases(table);
  add_bps_cases(table);
  add_object_motion_cases(table);
  add_request_cases(table);
  add_refine_cases(table);
  return table;
}

// ---- The comparison

std::string element_at(const OpOutput& out, uint64_t i) {
  std::ostringstream s;
  s << "element " << i;
  if (out.row_elements > 1) s << " (row " << i / out.row_elements << ", column " << i % out.row_elements << ")";
  return s.str();
}

void expect_untouched(const OpCase& c, const char* backend, const OpOutput& out) {
  for (uint32_t row : out.untouched_rows) {
    for (uint64_t k = 0; k < out.row_elements; ++k) {
      const uint64_t i = row * out.row_elements + k;
      // Bit for bit, NaN included: EXPECT_EQ would take two NaNs for different.
      ASSERT_TRUE(std::memcmp(&out.values[i], &out.before[i], sizeof(float)) == 0)
          << c.op << " " << c.shape << ": " << backend << " wrote " << out.name << " " << element_at(out, i)
          << ", which no piece covers: " << out.values[i] << ", was " << out.before[i];
    }
  }
}

void expect_parity(const OpCase& c, const OpOutput& cpu, const OpOutput& vulkan) {
  const Tolerance& tol = tolerance_of(c.op);
  ASSERT_EQ(cpu.values.size(), vulkan.values.size()) << c.op << " " << c.shape << ": " << cpu.name;
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  uint64_t worst = 0;
  double worst_fraction = -kInfinity, largest_difference = 0.0;
  for (uint64_t i = 0; i < cpu.values.size(); ++i) {
    const double want = cpu.values[i], got = vulkan.values[i];
    const double diff = std::fabs(got - want);
    const double fraction = std::isnan(diff) ? kInfinity : diff / (tol.abs + tol.rel * std::fabs(want));
    if (fraction > worst_fraction) worst = i, worst_fraction = fraction;
    largest_difference = std::max(largest_difference, std::isnan(diff) ? kInfinity : diff);
  }
  EXPECT_FALSE(std::all_of(cpu.values.begin(), cpu.values.end(), [](float v) { return v == kUnwritten; }))
      << c.op << " " << c.shape << ": the op wrote no element of " << cpu.name;
  const double want = cpu.values[worst], got = vulkan.values[worst];
  // The margin every output keeps, for whoever tunes kTolerances (ctest shows it with -V).
  std::cout << "[ parity ] " << c.op << " " << c.shape << " " << cpu.name << ": largest |vulkan - cpu| "
            << std::setprecision(3) << largest_difference << "; closest to the tolerance: " << element_at(cpu, worst)
            << ", cpu " << want << ", vulkan " << got << ", " << worst_fraction << " of it\n";
  EXPECT_LE(worst_fraction, 1.0) << c.op << " " << c.shape << ": " << cpu.name << " " << element_at(cpu, worst)
                                 << std::setprecision(9) << ": cpu " << want << ", vulkan " << got << ", |difference| "
                                 << std::setprecision(3) << std::fabs(got - want) << " > " << tol.abs << " + "
                                 << tol.rel << " * |cpu|";
}

class OpParity : public VulkanTest, public ::testing::WithParamInterface<OpCase> {};

TEST_P(OpParity, VulkanMatchesCpu) {
  const OpCase& c = GetParam();
  auto cpu = make_cpu_backend();
  auto vulkan = make_vulkan_backend(context(), {c.linear_variant});
  if (c.linear_variant != LinearVariant::automatic) {
    ASSERT_NE(vulkan->name().find("linear " + to_string(c.linear_variant)), std::string::npos) << vulkan->name();
  }
  const OpOutputs want = c.run(*cpu), got = c.run(*vulkan);
  ASSERT_EQ(want.size(), got.size());
  for (size_t i = 0; i < want.size(); ++i) {
    expect_untouched(c, "cpu", want[i]);
    expect_untouched(c, "vulkan", got[i]);
    expect_parity(c, want[i], got[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(Table, OpParity, ::testing::ValuesIn(op_cases()),
                         [](const auto& test_info) { return test_info.param.op + "_" + test_info.param.shape; });

// Every op with a tolerance has cases and every case's op a tolerance; an op added to Backend
// fails the count until it has its row in kTolerances and cases.
TEST(OpParityTable, CoversEveryBackendOp) {
  const std::vector<OpCase> table = op_cases();
  for (const Tolerance& t : kTolerances) {
    EXPECT_TRUE(std::any_of(table.begin(), table.end(), [&](const OpCase& c) { return c.op == t.op; })) << t.op;
  }
  for (const OpCase& c : table) EXPECT_NO_THROW(tolerance_of(c.op)) << c.op;
  EXPECT_EQ(std::size(kTolerances), 14u) << "toho::Backend has 14 ops";
}

}  // namespace
}  // namespace toho::testing
