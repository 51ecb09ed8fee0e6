// The motion inbetweener on both backends: against the PyTorch golden fixtures (tests/fixtures/,
// written by python/make_fixtures.py), and the properties the engine promises. Its ops, Vulkan
// against cpu: tests/op_parity_test.cpp; the whole pipeline: tests/generator_test.cpp.
#include <cmath>
#include <random>

#include "engine/device.hpp"
#include "runtime/math/motion_math.hpp"
#include "tests/backend_fixture.hpp"
#include "tests/expect_close.hpp"
#include "tests/expect_error.hpp"
#include "weights_format/safetensors.hpp"

namespace toho::testing {
namespace {

const std::string kFixtures = std::string(TOHO_SOURCE_DIR) + "/tests/fixtures/";

std::vector<float> fixture(const std::string& file, const std::string& name) {
  const weights::SafetensorsFile f(kFixtures + file);
  const auto* entry = f.find(name);
  if (entry == nullptr) throw Error(file + " has no tensor " + name);
  std::vector<float> values(entry->elements());
  weights::decode_to_f32(entry->dtype, f.bytes(*entry), values);
  return values;
}

std::vector<SegmentKeyframes> segments_from_x_h(const std::vector<float>& x_h, uint32_t pose) {
  std::vector<SegmentKeyframes> segments;
  const size_t in_h = 2 * pose + 3;
  for (size_t s = 0; s < x_h.size() / in_h; ++s) {
    const float* row = x_h.data() + s * in_h;
    SegmentKeyframes k;
    k.start_pose.assign(row, row + pose);
    k.end_pose.assign(row + pose, row + 2 * pose);
    for (int c = 0; c < 3; ++c) k.end_translation[c] = row[2 * pose + c];
    segments.push_back(std::move(k));
  }
  return segments;
}

std::vector<std::vector<float>> rows_of(const std::vector<float>& flat, size_t columns) {
  std::vector<std::vector<float>> rows;
  for (size_t r = 0; r < flat.size() / columns; ++r)
    rows.emplace_back(flat.begin() + r * columns, flat.begin() + (r + 1) * columns);
  return rows;
}

// Random keyframes: valid 6D poses of random rotations, translations within a few metres.
std::vector<SegmentKeyframes> random_segments(size_t count, uint32_t joints, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<SegmentKeyframes> segments(count);
  for (auto& s : segments) {
    for (auto* pose : {&s.start_pose, &s.end_pose}) {
      for (uint32_t j = 0; j < 6 * joints; ++j) pose->push_back(u(rng));
    }
    for (int c = 0; c < 3; ++c) s.start_translation[c] = 2 * u(rng), s.end_translation[c] = 2 * u(rng);
  }
  return segments;
}

// An untrained model's 6D outputs are sometimes nearly zero, where Gram-Schmidt turns rounding
// differences into large rotation differences. A trained model's poses are well away from
// that; this shifts the output bias so that every joint's 6D is near the identity's.
Model well_conditioned(Model model) {
  auto& bias = model.tensors.at("inbetween.inr.out.bias_shared").values;
  for (uint32_t j = 0; j < model.manifest.joints; ++j) bias[6 * j] += 3.0f, bias[6 * j + 4] += 3.0f;
  return model;
}

class InbetweenTest : public BackendTest {
 protected:
  void SetUp() override {
    BackendTest::SetUp();
    model_ = load_model(kFixtures + "tiny_model.safetensors");
  }
  Model model_;
};

TEST_P(InbetweenTest, HypernetworkAndSynthesisMatchPyTorch) {
  Inbetweener inbetweener(*backend_, model_);
  const Motion motion = inbetweener.synthesize(segments_from_x_h(fixture("tiny_hypernet.safetensors", "x_h"), 330));
  ASSERT_EQ(motion.layers(), 3u);
  const char* names[] = {"l1", "l2", "out"};
  for (size_t l = 0; l < motion.layers(); ++l) {
    const SynthesizedLayer layer = motion.synthesized_layer(l);
    std::vector<float> unpadded;
    for (size_t r = 0; r < layer.weight.size() / layer.w_row_stride; ++r) {
      const float* row = layer.weight.data() + r * layer.w_row_stride;
      unpadded.insert(unpadded.end(), row, row + layer.in_features);
      for (uint32_t i = layer.in_features; i < layer.w_row_stride; ++i) EXPECT_EQ(row[i], 0.0f) << "padding";
    }
    expect_close(unpadded, fixture("tiny_hypernet.safetensors", std::string(names[l]) + ".weight"), 1e-5f, 1e-4f,
                 std::string(names[l]) + ".weight");
    expect_close(layer.bias, fixture("tiny_hypernet.safetensors", std::string(names[l]) + ".bias"), 1e-5f, 1e-4f,
                 std::string(names[l]) + ".bias");
  }
}

TEST_P(InbetweenTest, EndToEndMatchesPyTorch) {
  const std::string file = "tiny_postprocess.safetensors";
  const auto theta_1 = fixture(file, "theta_1"), theta_T = fixture(file, "theta_T");
  const auto t_1 = fixture(file, "t_1"), t_T = fixture(file, "t_T");
  std::vector<SegmentKeyframes> segments(3);
  for (size_t s = 0; s < 3; ++s) {
    segments[s].start_pose.assign(theta_1.begin() + s * 330, theta_1.begin() + (s + 1) * 330);
    segments[s].end_pose.assign(theta_T.begin() + s * 330, theta_T.begin() + (s + 1) * 330);
    for (int c = 0; c < 3; ++c)
      segments[s].start_translation[c] = t_1[s * 3 + c], segments[s].end_translation[c] = t_T[s * 3 + c];
  }
  Inbetweener inbetweener(*backend_, model_);
  const MotionFrames frames = inbetweener.synthesize(segments).evaluate(rows_of(fixture(file, "tau"), 16));
  expect_close(frames.rotations, fixture(file, "R"), 2e-5f, 1e-4f, "rotations");
  expect_close(frames.translations, fixture(file, "t"), 2e-5f, 1e-4f, "translations");
  // The contact logits are the raw INR output's last 8 columns.
  const auto y = fixture(file, "y");
  std::vector<float> logits;
  for (size_t f = 0; f < 48; ++f) logits.insert(logits.end(), y.begin() + f * 341 + 333, y.begin() + (f + 1) * 341);
  expect_close(frames.contacts, logits, 2e-5f, 1e-4f, "contacts");
}

TEST_P(InbetweenTest, InrLayersMatchPyTorchOnTheFixtureWeights) {
  // The INR ops alone, on the synthesized weights PyTorch computed.
  const auto tau = fixture("tiny_inr.safetensors", "tau");
  const uint32_t rows = 48, sequences = 3;
  const std::vector<FramePiece> pieces = {{0, 0, 16}, {1, 16, 16}, {2, 32, 16}};
  struct Layer {
    const char* name;
    uint32_t in, out, x_features;
  };
  const Layer layers[] = {{"l1", 9, 16, 0}, {"l2", 25, 16, 16}, {"out", 25, 341, 16}};
  Tensor tau_t = backend_->create_tensor(rows);
  backend_->write(tau_t, tau);
  Tensor x, y;
  for (const auto& layer : layers) {
    const auto w = fixture("tiny_hypernet.safetensors", std::string(layer.name) + ".weight");
    const uint32_t stride = (layer.in + 3) & ~3u;
    std::vector<float> padded(uint64_t{sequences} * layer.out * stride, 0.0f);
    for (size_t r = 0; r < uint64_t{sequences} * layer.out; ++r)
      std::copy_n(w.begin() + r * layer.in, layer.in, padded.begin() + r * stride);
    Tensor wt = backend_->create_tensor(padded.size()), bt = backend_->create_tensor(uint64_t{sequences} * layer.out);
    backend_->write(wt, padded);
    backend_->write(bt, fixture("tiny_hypernet.safetensors", std::string(layer.name) + ".bias"));
    y = backend_->create_tensor(uint64_t{rows} * layer.out);
    InrLayerParams p;
    p.pieces = pieces, p.rows = rows, p.sequences = sequences, p.out_features = layer.out;
    p.x_features = layer.x_features, p.time_frequencies = 4, p.x_row_stride = 16, p.w_row_stride = stride;
    p.y_row_stride = layer.out, p.activation = layer.out == 341 ? Activation::none : Activation::relu;
    backend_->inr_layer(p, {layer.x_features ? &x : nullptr, &tau_t, &wt, &bt, &y});
    x = y;
  }
  std::vector<float> out(uint64_t{rows} * 341);
  backend_->read(y, out);
  expect_close(out, fixture("tiny_inr.safetensors", "y"), 2e-5f, 1e-4f, "INR output");
}

TEST_P(InbetweenTest, EndpointsReturnTheKeyframesExactly) {
  Inbetweener inbetweener(*backend_, model_);
  const auto segments = random_segments(2, 55, 4);
  const std::vector<std::vector<float>> taus = {{0.0f, 0.5f, 1.0f}, {1.0f, 0.0f}};
  const MotionFrames frames = inbetweener.synthesize(segments).evaluate(taus);
  auto check = [&](uint64_t frame, const SegmentKeyframes& s, bool start) {
    const auto& pose = start ? s.start_pose : s.end_pose;
    for (uint32_t j = 0; j < 55; ++j) {
      const auto r = runtime::rotation_from_6d(pose.data() + 6 * j);
      for (int e = 0; e < 9; ++e) ASSERT_EQ(frames.rotations[(frame * 55 + j) * 9 + e], r[e]) << "frame " << frame;
    }
    const auto& t = start ? s.start_translation : s.end_translation;
    for (int c = 0; c < 3; ++c) ASSERT_EQ(frames.translations[frame * 3 + c], t[c]) << "frame " << frame;
  };
  check(0, segments[0], true);
  check(2, segments[0], false);
  check(3, segments[1], false);
  check(4, segments[1], true);
}

TEST_P(InbetweenTest, UpsamplingIsExactWithinABackend) {
  Inbetweener inbetweener(*backend_, model_);
  const Motion motion = inbetweener.synthesize(random_segments(2, 55, 5));
  const std::vector<float> dense = tau_uniform(512);
  std::vector<float> sparse;
  for (size_t i = 0; i < dense.size(); i += 8) sparse.push_back(dense[i]);
  const MotionFrames a = motion.evaluate(std::vector<std::vector<float>>{dense, dense});
  const MotionFrames b = motion.evaluate(std::vector<std::vector<float>>{sparse, sparse});
  for (uint64_t s = 0; s < 2; ++s) {
    for (uint64_t i = 0; i < sparse.size(); ++i) {
      const uint64_t fa = a.offsets[s] + 8 * i, fb = b.offsets[s] + i;
      for (int e = 0; e < 55 * 9; ++e) ASSERT_EQ(a.rotations[fa * 495 + e], b.rotations[fb * 495 + e]) << "frame " << i;
      for (int c = 0; c < 3; ++c) ASSERT_EQ(a.translations[fa * 3 + c], b.translations[fb * 3 + c]);
      for (int c = 0; c < 8; ++c) ASSERT_EQ(a.contacts[fa * 8 + c], b.contacts[fb * 8 + c]);
    }
  }
}

TEST_P(InbetweenTest, RaggedBatchEqualsItsSequencesOneByOne) {
  Inbetweener inbetweener(*backend_, well_conditioned(model_));
  const auto segments = random_segments(3, 55, 6);
  const std::vector<std::vector<float>> taus = {tau_uniform(7), tau_dense_start(40, 1.1), {0.3f}};
  const MotionFrames together = inbetweener.synthesize(segments).evaluate(taus);
  for (size_t s = 0; s < 3; ++s) {
    const MotionFrames alone = inbetweener.synthesize(std::span(&segments[s], 1)).evaluate(std::span(&taus[s], 1));
    const auto first = static_cast<std::ptrdiff_t>(together.offsets[s]);
    const std::span<const float> rot(together.rotations.data() + first * 495, alone.rotations.size());
    const std::span<const float> trans(together.translations.data() + first * 3, alone.translations.size());
    expect_close(rot, alone.rotations, 1e-6f, 1e-5f, "rotations of sequence " + std::to_string(s));
    expect_close(trans, alone.translations, 1e-6f, 1e-5f, "translations of sequence " + std::to_string(s));
  }
}

TEST_P(InbetweenTest, SequenceGroupsGiveTheSameMotion) {
  // Large batches are synthesized in groups that fit one op (128 MiB bindings on lavapipe);
  // groups of 2 here, with chunks that also cut across sequences.
  const Model model = well_conditioned(model_);
  Inbetweener whole(*backend_, model), grouped(*backend_, model, 2);
  const auto segments = random_segments(5, 55, 13);
  const std::vector<std::vector<float>> taus = {
      tau_uniform(9), {0.2f}, tau_uniform(30), tau_uniform(4), tau_uniform(17)};
  const Motion a = whole.synthesize(segments), b = grouped.synthesize(segments);
  MotionFrames fa = a.evaluate(taus), fb;
  fb.rotations.resize(fa.rotations.size());
  fb.translations.resize(fa.translations.size());
  b.evaluate(taus, 7, [&](uint64_t first, uint64_t, auto rot, auto trans, auto) {
    std::copy(rot.begin(), rot.end(), fb.rotations.begin() + static_cast<std::ptrdiff_t>(first * 495));
    std::copy(trans.begin(), trans.end(), fb.translations.begin() + static_cast<std::ptrdiff_t>(first * 3));
  });
  expect_close(fb.rotations, fa.rotations, 1e-6f, 1e-5f, "rotations");
  expect_close(fb.translations, fa.translations, 1e-6f, 1e-5f, "translations");
  EXPECT_EQ(b.synthesized_layer(2).bias.size(), a.synthesized_layer(2).bias.size());
}

TEST_P(InbetweenTest, BadInputsAreNamed) {
  Inbetweener inbetweener(*backend_, model_);
  const auto expect_error = expect_error_containing;
  auto segments = random_segments(2, 55, 7);
  expect_error([&] { inbetweener.synthesize({}); }, "no segments");
  segments[1].end_pose.pop_back();
  expect_error([&] { inbetweener.synthesize(segments); }, "segment 1: end_pose has 329 values, the model needs 330");
  segments[1].end_pose.push_back(std::nanf(""));
  expect_error([&] { inbetweener.synthesize(segments); }, "segment 1: end_pose[329] is not finite");
  segments[1].end_pose.back() = 0.5f;
  const Motion motion = inbetweener.synthesize(segments);
  expect_error([&] { motion.evaluate(std::vector<std::vector<float>>{{0.5f}}); }, "1 tau vectors for 2 sequences");
  expect_error(
      [&] {
        motion.evaluate(std::vector<std::vector<float>>{{0.5f}, {0.1f, 0.2f, 0.3f, std::nanf("")}});
      },
      "tau for sequence 1: value 3 is NaN");
  expect_error(
      [&] {
        motion.evaluate(std::vector<std::vector<float>>{{1.5f}, {0.5f}});
      },
      "tau for sequence 0: value 0 is 1.5");
  expect_error([&] { motion.evaluate(std::vector<std::vector<float>>{{}, {0.5f}}); }, "tau for sequence 0");
  expect_error([&] { motion.synthesized_layer(3); }, "layer 3 of 3");
}

TOHO_BOTH_BACKENDS(InbetweenTest);

using InbetweenVulkanTest = VulkanTest;

TEST_F(InbetweenVulkanTest, OneSubmitPerChunk) {
  const Model model = load_model(kFixtures + "tiny_model.safetensors");
  auto vulkan = make_vulkan_backend(context());
  Inbetweener inbetweener(*vulkan, model);
  const Motion motion = inbetweener.synthesize(random_segments(3, 55, 11));
  vulkan->finish();
  const std::vector<std::vector<float>> taus = {tau_uniform(100), tau_uniform(50), tau_uniform(57)};  // 207 frames
  uint64_t chunks = 0;
  const uint64_t before = context().submit_count();
  motion.evaluate(taus, 64, [&](uint64_t, uint64_t rows, auto, auto, auto) {
    ++chunks;
    EXPECT_LE(rows, 64u);
  });
  EXPECT_EQ(chunks, 4u);
  EXPECT_EQ(context().submit_count() - before, chunks);
}

TEST_F(InbetweenVulkanTest, AMillionFramesInBoundedMemory) {
  const Model model = load_model(kFixtures + "tiny_model.safetensors");
  auto vulkan = make_vulkan_backend(context());
  Inbetweener inbetweener(*vulkan, model);
  const Motion motion = inbetweener.synthesize(random_segments(4, 55, 12));
  const std::vector<std::vector<float>> taus(4, tau_uniform(250000));
  uint64_t next = 0;
  motion.evaluate(taus, Motion::kDefaultChunkFrames, [&](uint64_t first, uint64_t rows, auto rot, auto trans, auto) {
    EXPECT_EQ(first, next);
    EXPECT_LE(rows, Motion::kDefaultChunkFrames);
    EXPECT_TRUE(std::isfinite(rot[0]) && std::isfinite(trans[rows * 3 - 1]));
    next += rows;
  });
  EXPECT_EQ(next, 1'000'000u);
  // Device memory: the resident weights plus one chunk's buffers, whatever the frame count.
  EXPECT_LE(engine::device_of(context()).tensor_arena()->stats().reserved_bytes, 128ull << 20);
}

}  // namespace
}  // namespace toho::testing
