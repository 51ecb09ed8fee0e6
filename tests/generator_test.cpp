// The four-stage runtime end to end on the tiny fixture model and the procedural body:
// backends against each other, run to run, batched against one by one, one submit per
// chunk, the object still through the approach and rigid in a rigid hand, bad requests.
#include <algorithm>
#include <cmath>
#include <random>

#include "runtime/pipeline/request_envelope.hpp"
#include "tests/expect_close.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

const std::string kModel = std::string(TOHO_SOURCE_DIR) + "/tests/fixtures/tiny_model.safetensors";

// An untrained model's 6D outputs can be nearly degenerate; as in inbetween_test, shift the
// pose biases toward the identity so that fp32 differences stay small.
Model well_conditioned(Model model) {
  const uint32_t joints = model.manifest.joints;
  auto& goal_bias = model.tensors.at("goal_net.head_pose.bias").values;
  auto& inr_bias = model.tensors.at("inbetween.inr.out.bias_shared").values;
  for (uint32_t j = 0; j < joints; ++j) {
    goal_bias[6 * j] += 3.0f, goal_bias[6 * j + 4] += 3.0f;
    inr_bias[6 * j] += 3.0f, inr_bias[6 * j + 4] += 3.0f;
  }
  return model;
}

// The right hand (joints 40..54) held at the identity by every network: goal-net pose rows,
// the INR output layer's shared rows and its connector db rows.
Model rigid_right_hand(Model model) {
  const ModelManifest& m = model.manifest;
  auto zero_rows = [&](const std::string& name, uint32_t first, uint32_t count, uint32_t columns) {
    auto& w = model.tensors.at(name).values;
    std::fill(w.begin() + uint64_t{first} * columns, w.begin() + uint64_t{first + count} * columns, 0.0f);
  };
  const uint32_t first = 6 * 40, count = 6 * 15;
  zero_rows("goal_net.head_pose.weight", first, count, m.goal_hidden);
  zero_rows("inbetween.inr.out.weight_shared", first, count, m.inr_width + m.time_embedding_size());
  const auto db = static_cast<uint32_t>(m.connector_size() - m.inr_output());
  zero_rows("inbetween.hyper.connector.weight", db + first, count, m.hyper_hidden);
  zero_rows("inbetween.hyper.connector.bias", db + first, count, 1);
  for (const char* name : {"goal_net.head_pose.bias", "inbetween.inr.out.bias_shared"}) {
    auto& b = model.tensors.at(name).values;
    for (uint32_t j = 40; j < 55; ++j) {
      const float identity[6] = {1, 0, 0, 0, 1, 0};
      std::copy(identity, identity + 6, b.begin() + 6 * j);
    }
  }
  return model;
}

std::vector<GenerateRequest> some_requests(size_t count) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<GenerateRequest> requests(count);
  for (size_t i = 0; i < count; ++i) {
    GenerateRequest& q = requests[i];
    q.task = i % 2 ? "pass" : "lift";
    std::vector<float> points;
    for (int k = 0; k < 3 * static_cast<int>(40 + 13 * i); ++k) points.push_back(0.05f * u(rng));
    q.object = std::make_shared<ObjectShape>(object_from_points("blob", points));
    q.object_translation = {0.3f * u(rng), 0.8f + 0.1f * u(rng), 0.4f + 0.1f * u(rng)};
    q.object_rotation = rotation_from_axis_angle({0.3f * u(rng), 1.2f * u(rng), 0.2f * u(rng)});
    for (auto& b : q.betas) b = u(rng);
    const Matrix3 root = rotation_from_axis_angle({0.0f, 2.5f * u(rng), 0.0f});
    for (uint32_t j = 0; j < 55; ++j) {
      const auto r6 = j == 0 ? rot6d_from_rotation(root) : std::array<float, 6>{1, 0, 0, 0, 1, 0};
      q.start_pose.insert(q.start_pose.end(), r6.begin(), r6.end());
    }
    q.start_translation = {2.0f * u(rng), 0.1f * u(rng), 2.0f * u(rng)};
    q.seed = 100 + i;
    q.approach.tau = tau_uniform(static_cast<uint32_t>(9 + 5 * i));
    q.manipulation.tau = i == 2 ? tau_dense_start(12, 1.2) : tau_uniform(static_cast<uint32_t>(7 + i));
  }
  return requests;
}

void expect_motions_close(const GeneratedMotion& a, const GeneratedMotion& b, float tolerance,
                          const std::string& what) {
  ASSERT_EQ(a.error, b.error) << what;
  ASSERT_EQ(a.frames, b.frames) << what;
  EXPECT_EQ(a.segment, b.segment) << what;
  expect_close(a.tau, b.tau, 0.0f, 0.0f, what + " tau");
  expect_close(a.rotations, b.rotations, tolerance, tolerance, what + " rotations");
  expect_close(a.translation, b.translation, tolerance, tolerance, what + " translation");
  expect_close(a.joints, b.joints, tolerance, tolerance, what + " joints");
  expect_close(a.object_rotation, b.object_rotation, tolerance, tolerance, what + " object rotation");
  expect_close(a.object_translation, b.object_translation, tolerance, tolerance, what + " object translation");
  expect_close(a.contacts, b.contacts, tolerance, tolerance, what + " contacts");
}

class GeneratorTest : public VulkanTest {
 protected:
  void SetUp() override {
    VulkanTest::SetUp();
    model_ = well_conditioned(load_model(kModel));
  }
  Model model_;
};

TEST_F(GeneratorTest, VulkanMatchesCpuRunToRunAndOneByOne) {
  auto cpu = make_cpu_backend();
  auto vulkan = make_vulkan_backend(context());
  const Generator on_cpu(*cpu, model_, procedural_body()), on_vulkan(*vulkan, model_, procedural_body());
  const auto requests = some_requests(3);
  const auto a = on_cpu.generate(requests), b = on_vulkan.generate(requests), again = on_vulkan.generate(requests);
  for (size_t i = 0; i < requests.size(); ++i) {
    const std::string at = "request " + std::to_string(i);
    ASSERT_TRUE(a[i].error.empty()) << a[i].error;
    // The approach's last frame (τ = 1) is the touch frame: the manipulation's first is not repeated.
    EXPECT_EQ(a[i].frames, requests[i].approach.tau.size() + requests[i].manipulation.tau.size() - 1) << at;
    expect_motions_close(b[i], a[i], 2e-4f, at + " vulkan vs cpu");
    expect_motions_close(again[i], b[i], 0.0f, at + " run to run");
  }
  // One by one (each request keeps its latent stream) gives the batch's motions.
  for (size_t i = 0; i < requests.size(); ++i) {
    GenerateRequest alone = requests[i];
    alone.stream = static_cast<int64_t>(i);
    const auto single = on_vulkan.generate(std::span(&alone, 1));
    expect_motions_close(single[0], b[i], 1e-5f, "request " + std::to_string(i) + " alone vs batched");
  }
}

TEST_F(GeneratorTest, OneSubmitPerChunk) {
  auto vulkan = make_vulkan_backend(context());
  const Generator generator(*vulkan, model_, procedural_body());
  const auto requests = some_requests(5);
  GenerateOptions options;
  options.max_chunk_requests = 2;
  GenerateStats stats;
  const uint64_t before = context().submit_count();
  const auto motions = generator.generate(requests, options, &stats);
  EXPECT_EQ(stats.chunks, 3u);
  EXPECT_EQ(context().submit_count() - before, stats.chunks);
  for (const auto& g : motions) EXPECT_TRUE(g.error.empty()) << g.error;
}

TEST_F(GeneratorTest, TheObjectWaitsThenMovesWithARigidHand) {
  const Model model = rigid_right_hand(model_);
  auto cpu = make_cpu_backend();
  const Generator generator(*cpu, model, procedural_body());
  const auto requests = some_requests(2);
  const auto motions = generator.generate(requests);
  BodyRig rig(*cpu, procedural_body());
  for (size_t i = 0; i < motions.size(); ++i) {
    const GeneratedMotion& g = motions[i];
    ASSERT_TRUE(g.error.empty()) << g.error;
    // The markers of every frame, from the motion's own parameters.
    auto up = [&](std::span<const float> v) {
      Tensor t = cpu->create_tensor(v.size());
      cpu->write(t, v);
      return t;
    };
    const BodyShapes shapes = rig.shape(up(requests[i].betas), 1, false);
    const std::vector<FramePiece> pieces = {{0, 0, g.frames}};
    const BodyFrames frames = rig.pose(shapes, pieces, g.frames, up(g.rotations), up(g.translation));
    std::vector<float> markers(frames.markers.size());
    cpu->read(frames.markers, markers);
    const uint32_t m = rig.marker_count();
    std::vector<double> reference;
    for (uint32_t f = 0; f < g.frames; ++f) {
      const float* r = &g.object_rotation[9 * f];
      const float* t = &g.object_translation[3 * f];
      if (g.segment[f] == 0) {
        for (int k = 0; k < 9; ++k) ASSERT_EQ(r[k], requests[i].object_rotation[k]) << "frame " << f;
        for (int k = 0; k < 3; ++k) ASSERT_EQ(t[k], requests[i].object_translation[k]) << "frame " << f;
        continue;
      }
      // Palm and fingertips in the object's frame: rot^T (v - t), the same all through.
      std::vector<double> local;
      for (uint32_t k = 0; k < 6; ++k) {
        for (int a = 0; a < 3; ++a) {
          double x = 0;
          for (int c = 0; c < 3; ++c) x += r[3 * c + a] * (markers[(f * m + k) * 3 + c] - t[c]);
          local.push_back(x);
        }
      }
      if (reference.empty()) reference = local;
      for (size_t k = 0; k < local.size(); ++k) {
        ASSERT_NEAR(local[k], reference[k], 1e-3)
            << "request " << i << " frame " << f << ": the hand slid on the object";
      }
    }
    EXPECT_FALSE(reference.empty());
    // ... and the hand did carry it somewhere.
    const float* first = &g.object_translation[0];
    const float* last = &g.object_translation[3 * (g.frames - 1)];
    EXPECT_GT(std::hypot(last[0] - first[0], last[1] - first[1], last[2] - first[2]), 0.01) << "request " << i;
  }
}

// Frame `f` of `a` equals, bit for bit, the frame of `b` in the same segment at the same τ.
void expect_frame_in(const GeneratedMotion& a, uint32_t f, const GeneratedMotion& b, const std::string& what) {
  uint32_t g = 0;
  while (g < b.frames && !(b.segment[g] == a.segment[f] && b.tau[g] == a.tau[f])) ++g;
  ASSERT_LT(g, b.frames) << what << ": no frame at segment " << int{a.segment[f]} << " τ " << a.tau[f];
  auto same = [&](const std::vector<float>& x, const std::vector<float>& y, size_t width, const char* name) {
    if (x.empty() && y.empty()) return;
    EXPECT_TRUE(std::equal(x.begin() + f * width, x.begin() + (f + 1) * width, y.begin() + g * width))
        << what << ": " << name << " of frame " << f << " (τ " << a.tau[f] << ")";
  };
  same(a.rotations, b.rotations, 55 * 9, "rotations");
  same(a.translation, b.translation, 3, "translation");
  same(a.joints, b.joints, 55 * 3, "joints");
  same(a.object_rotation, b.object_rotation, 9, "object rotation");
  same(a.object_translation, b.object_translation, 3, "object translation");
  same(a.contacts, b.contacts, a.contacts.size() / std::max<size_t>(a.frames, 1), "contacts");
  EXPECT_EQ(a.time[f], b.time[g]) << what;
}

// toho upsample's path: the keyframes of a batched run, given back one request at a time with
// other τ (denser, a single frame, out of order), give every frame at a τ the run had bit for
// bit, on both backends; with stage 5 too (it plans on its own τ grid). Without refinement no
// object is needed; with it, the hand's reach uses the object's points.
class KeyframesRemake : public GeneratorTest, public ::testing::WithParamInterface<bool> {};

TEST_P(KeyframesRemake, TheSameFramesAtOtherTau) {
  const bool refine = GetParam();
  GenerateOptions options;
  options.refine = refine;
  auto cpu = make_cpu_backend();
  auto vulkan = make_vulkan_backend(context());
  for (Backend* backend : {cpu.get(), static_cast<Backend*>(vulkan.get())}) {
    const Generator generator(*backend, model_, procedural_body());
    const auto requests = some_requests(3);
    const auto runs = generator.generate(requests, options);
    for (size_t i = 0; i < requests.size(); ++i) {
      const std::string at = backend->name() + " request " + std::to_string(i);
      ASSERT_TRUE(runs[i].error.empty()) << runs[i].error;
      ASSERT_EQ(runs[i].keyframes.goal_output.size() % 2, 0u);
      EXPECT_EQ(runs[i].refinement.has_value(), refine) << at;
      GenerateRequest again = requests[i];
      if (!refine) again.object.reset();
      again.keyframes = runs[i].keyframes;
      // The approach twice as dense; the manipulation's own τ reversed with points between.
      again.approach.tau = tau_uniform(static_cast<uint32_t>(2 * requests[i].approach.tau.size() - 1));
      std::vector<float> m = requests[i].manipulation.tau;
      for (size_t k = 0; k + 1 < requests[i].manipulation.tau.size(); ++k) {
        m.push_back(0.5f * (requests[i].manipulation.tau[k] + requests[i].manipulation.tau[k + 1]));
      }
      std::reverse(m.begin(), m.end());
      again.manipulation.tau = m;
      const auto remade = generator.generate(std::span(&again, 1), options);
      ASSERT_TRUE(remade[0].error.empty()) << remade[0].error;
      EXPECT_EQ(remade[0].keyframes.goal_output, runs[i].keyframes.goal_output) << at;
      for (uint32_t f = 0; f < runs[i].frames; ++f) expect_frame_in(runs[i], f, remade[0], at);
      // One approach frame alone: a one-row product.
      again.approach.tau = {runs[i].tau[3]};
      again.manipulation.tau = {0.0f};
      const auto single = generator.generate(std::span(&again, 1), options);
      ASSERT_TRUE(single[0].error.empty()) << single[0].error;
      expect_frame_in(runs[i], 3, single[0], at + " one frame");
    }
    // Keyframes of another model's size are refused by name.
    GenerateRequest wrong = requests[0];
    wrong.keyframes = runs[0].keyframes;
    wrong.keyframes->goal_output.pop_back();
    const auto refused = generator.generate(std::span(&wrong, 1), options);
    EXPECT_NE(refused[0].error.find("request 0: keyframes hold"), std::string::npos) << refused[0].error;
  }
}

INSTANTIATE_TEST_SUITE_P(RefineOffOn, KeyframesRemake, ::testing::Bool(),
                         [](const auto& test_info) { return test_info.param ? "refined" : "raw"; });

TEST_F(GeneratorTest, BadRequestsAreNamedAndTheOthersRun) {
  auto cpu = make_cpu_backend();
  const Generator generator(*cpu, model_, procedural_body());
  auto requests = some_requests(6);
  requests[0].task = "juggle";
  requests[1].betas[4] = std::nanf("");
  requests[2].object.reset();
  requests[3].manipulation.tau = {0.0f, 0.5f, 1.5f};
  requests[5].start_pose.resize(12);
  const auto motions = generator.generate(requests);
  const char* expected[] = {"request 0: task 'juggle' is not one of the model's tasks (lift, pass)",
                            "request 1: betas[4] is not finite",
                            "request 2: object is missing",
                            "request 3: manipulation tau: value 2 is 1.5, outside [0, 1]",
                            nullptr,
                            "request 5: start_pose has 12 values, expected 330"};
  for (size_t i = 0; i < requests.size(); ++i) {
    if (expected[i] == nullptr) {
      EXPECT_TRUE(motions[i].error.empty()) << motions[i].error;
      EXPECT_GT(motions[i].frames, 0u);
    } else {
      EXPECT_NE(motions[i].error.find(expected[i]), std::string::npos) << motions[i].error;
      EXPECT_EQ(motions[i].frames, 0u);
    }
  }
}

// The model's envelope (docs/WEIGHTS.md, "The envelope"): the figures of a request, and a
// warning per figure outside its range; the request still runs.
TEST(GeneratorEnvelope, FiguresOfARequestInItsCanonicalFrame) {
  // The 10 x 6 x 4 cm box turned 90 degrees about z: its 10 cm side is now vertical.
  const ObjectShape box = builtin_object("box");
  const float half_pi = 1.5707963267948966f;
  const auto f = runtime::request_figures(box, rotation_from_axis_angle({0, 0, half_pi}), {1.0f, 0.8f, 1.0f});
  EXPECT_NEAR(f.object_distance, std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(f.object_azimuth, 45.0, 1e-5);
  EXPECT_NEAR(f.object_height, 0.8 - 0.05, 1e-6);
  EXPECT_NEAR(f.object_size, 0.1, 1e-6) << "the object-local box, whatever the pose";
  // To the person's right (-x) and behind; unturned, 1 cm into the floor (its 6 cm side is vertical).
  const auto g = runtime::request_figures(box, rotation_from_axis_angle({0, 0, 0}), {-0.5f, 0.02f, -1.0f});
  EXPECT_NEAR(g.object_azimuth, -180.0 + 26.565051177077986, 1e-5);
  EXPECT_NEAR(g.object_height, -0.01, 1e-6);
}

TEST(GeneratorEnvelope, WarningsShowTheValueApartFromTheBound) {
  ModelEnvelope envelope;
  envelope.object_size = {0.06, 0.45};
  envelope.object_height = {0.0, 1.75};
  runtime::RequestFigures f;
  f.object_size = 0.0596;
  f.object_height = 0.8;
  const std::vector<float> betas(10, 0.0f);
  EXPECT_EQ(runtime::envelope_warnings(envelope, f, betas),
            std::vector<std::string>{"object_size 0.0596 m is outside the model's envelope [0.0600, 0.4500] m"});
  f.object_size = 0.5;
  f.object_height = -0.1;
  EXPECT_EQ(runtime::envelope_warnings(envelope, f, betas),
            (std::vector<std::string>{"object_height -0.10 m is outside the model's envelope [0.00, 1.75] m",
                                      "object_size 0.50 m is outside the model's envelope [0.06, 0.45] m"}));
}

TEST(GeneratorEnvelope, RequestsOutsideItAreWarnedAboutAndStillRun) {
  Model model = well_conditioned(load_model(kModel));
  ModelEnvelope envelope;
  envelope.object_distance = {0.4, 4.0};
  envelope.object_azimuth = {-90, 90};
  envelope.object_height = {0.0, 1.75};
  envelope.object_size = {0.03, 0.45};
  envelope.betas = {-2.0, 2.0};
  model.manifest.envelope = envelope;
  auto cpu = make_cpu_backend();
  const Generator generator(*cpu, model, procedural_body());
  // The rest pose facing +z from the origin; a 10 cm cube of points.
  std::vector<float> cube;
  for (int i = 0; i < 8; ++i)
    cube.insert(cube.end(), {i & 1 ? 0.05f : -0.05f, i & 2 ? 0.05f : -0.05f, i & 4 ? 0.05f : -0.05f});
  const auto object = std::make_shared<ObjectShape>(object_from_points("cube", cube));
  auto request = [&](std::array<float, 3> at) {
    GenerateRequest q;
    q.task = "lift";
    q.object = object;
    q.object_translation = at;
    q.approach.tau = tau_uniform(6);
    q.manipulation.tau = tau_uniform(5);
    return q;
  };
  std::vector<GenerateRequest> requests = {request({0.0f, 0.9f, 10.0f}), request({0.2f, 0.9f, 1.0f}),
                                           request({0.5f, 0.9f, -1.0f}), request({0.2f, 2.5f, 1.0f}),
                                           request({0.2f, 0.9f, 1.0f})};
  requests[4].betas[3] = 2.5f;
  const auto motions = generator.generate(requests);
  const std::vector<std::vector<std::string>> expected = {
      {"request 0: object_distance 10.00 m is outside the model's envelope [0.40, 4.00] m"},
      {},
      {"request 2: object_azimuth 153.43 degrees is outside the model's envelope [-90.00, 90.00] degrees"},
      {"request 3: object_height 2.45 m is outside the model's envelope [0.00, 1.75] m"},
      {"request 4: betas[3] 2.50 is outside the model's envelope [-2.00, 2.00]"}};
  for (size_t i = 0; i < requests.size(); ++i) {
    EXPECT_TRUE(motions[i].error.empty()) << motions[i].error;
    EXPECT_EQ(motions[i].frames, 10u) << "request " << i << " still runs";
    EXPECT_EQ(motions[i].warnings, expected[i]) << "request " << i;
  }
  // Without an envelope, none of them is warned about.
  model.manifest.envelope.reset();
  const Generator without(*cpu, model, procedural_body());
  for (const auto& g : without.generate(requests)) EXPECT_TRUE(g.warnings.empty()) << g.warnings.front();
}

}  // namespace
}  // namespace toho::testing
