// The runtime's glue ops on both backends, against their known answers (the segment frame puts
// the start pelvis at the origin facing +z; going back inverts it). Vulkan against cpu:
// tests/op_parity_test.cpp.
#include <cmath>
#include <random>

#include "runtime/math/motion_math.hpp"
#include "tests/backend_fixture.hpp"
#include "tests/expect_error.hpp"

namespace toho::testing {
namespace {

constexpr uint32_t kJoints = 55;

struct Inputs {
  uint32_t requests;
  std::vector<float> sampler_out, initial, goal_input, goal_out, start, rest_joints;
};

std::vector<float> random_6d(std::mt19937& rng, size_t joints) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> out;
  for (size_t j = 0; j < joints; ++j) {
    const Matrix3 r = rotation_from_axis_angle({u(rng), 3.0f * u(rng), u(rng)});
    out.insert(out.end(), r.begin(), r.begin() + 6);
  }
  return out;
}

Inputs random_inputs(uint32_t requests, uint32_t goal_stride, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Inputs in{requests, {}, {}, {}, {}, {}, {}};
  for (uint32_t r = 0; r < requests; ++r) {
    in.sampler_out.insert(in.sampler_out.end(), {0.1f * u(rng), 0.1f * u(rng), 0.1f * u(rng)});
    const auto r6 = random_6d(rng, 1);
    in.sampler_out.insert(in.sampler_out.end(), r6.begin(), r6.end());
    in.sampler_out.push_back(7.0f);  // a padding column the op must not read
    const Matrix3 init = rotation_from_axis_angle({u(rng), u(rng), u(rng)});
    in.initial.insert(in.initial.end(), init.begin(), init.end());
    in.initial.insert(in.initial.end(), {u(rng), 1.0f + u(rng), u(rng)});
    const auto start = random_6d(rng, kJoints);
    in.start.insert(in.start.end(), start.begin(), start.end());
    in.start.insert(in.start.end(), {2 * u(rng), 0.1f * u(rng), 2 * u(rng)});
    for (uint32_t j = 0; j < kJoints; ++j)
      in.rest_joints.insert(in.rest_joints.end(), {0.1f * u(rng), 0.2f * u(rng), 0.1f * u(rng)});
  }
  in.goal_input.assign(2ull * requests * goal_stride, 5.0f);
  for (uint32_t row = 0; row < 2 * requests; ++row) {
    const auto pose = random_6d(rng, kJoints);
    in.goal_out.insert(in.goal_out.end(), pose.begin(), pose.end());
    in.goal_out.insert(in.goal_out.end(), {2 * u(rng), 0.1f * u(rng), 2 * u(rng)});
    in.goal_out.insert(in.goal_out.end(), goal_stride - 6 * kJoints - 3, 9.0f);
  }
  return in;
}

struct Outputs {
  std::vector<float> goal_input, bps_rotations, x_h, key_rotations, key_translations, frames, rotations, translations;
};

// Runs the three ops; the frame ops turn the key translations and rotations of every segment
// back with segment_to_canonical (two rows per segment: its start and end keyframes).
Outputs run(Backend& backend, const Inputs& in, uint32_t goal_stride) {
  const uint32_t n = in.requests;
  auto up = [&](std::span<const float> v) { return upload_to(backend, v); };
  auto down = [&](const Tensor& t) { return download_from(backend, t); };
  const Tensor sampler_out = up(in.sampler_out), initial = up(in.initial), goal_out = up(in.goal_out),
               start = up(in.start), rest = up(in.rest_joints);
  Tensor goal_input = up(in.goal_input), bps_rotations = backend.create_tensor(2ull * n * 9);
  backend.object_placement({n, 10, goal_stride, 4}, {&sampler_out, &initial, &goal_input, &bps_rotations});
  Tensor x_h = backend.create_tensor(2ull * n * (12 * kJoints + 3)),
         key_rotations = backend.create_tensor(2ull * n * 2 * kJoints * 9),
         key_translations = backend.create_tensor(2ull * n * 6), frames = backend.create_tensor(2ull * n * 4);
  backend.segment_keyframes({n, kJoints, goal_stride},
                            {&goal_out, &start, &rest, &x_h, &key_rotations, &key_translations, &frames});
  Outputs out;
  out.goal_input = down(goal_input), out.bps_rotations = down(bps_rotations), out.x_h = down(x_h);
  out.key_rotations = down(key_rotations), out.key_translations = down(key_translations), out.frames = down(frames);
  // Rows 2s, 2s + 1: segment s's keyframes, taken back to the canonical frame.
  std::vector<FramePiece> pieces;
  for (uint32_t s = 0; s < 2 * n; ++s) pieces.push_back({s, 2 * s, 2});
  Tensor rotations = up(out.key_rotations), translations = up(out.key_translations);
  backend.segment_to_canonical({pieces, 4 * n, n, kJoints}, {&frames, &rest, &rotations, &translations});
  out.rotations = down(rotations), out.translations = down(translations);
  return out;
}

using RequestOpsTest = BackendTest;

TEST_P(RequestOpsTest, TheFramesHaveTheirKnownAnswersAndRoundTrip) {
  std::mt19937 rng(12);
  for (uint32_t requests : {1u, 3u, 67u}) {  // 134 segments: more than one workgroup
    const uint32_t goal_stride = 6 * kJoints + 3 + 5;
    const Inputs in = random_inputs(requests, goal_stride, rng);
    const Outputs a = run(*backend_, in, goal_stride);
    const uint32_t n = requests;
    for (uint32_t r = 0; r < n; ++r) {
      // object_placement: t_final = t_init + t_off at column 4 of the task row only.
      for (int c = 0; c < 3; ++c) {
        EXPECT_FLOAT_EQ(a.goal_input[(n + r) * goal_stride + 4 + c],
                        in.initial[12 * r + 9 + c] + in.sampler_out[10 * r + c]);
        EXPECT_EQ(a.goal_input[r * goal_stride + 4 + c], 5.0f) << "a touch row was written";
      }
    }
    for (uint32_t s = 0; s < 2 * n; ++s) {
      const uint32_t r = s % n;
      // The start keyframe's pelvis lies on the segment's vertical axis, facing +z.
      const float* t1 = &a.key_translations[6 * s];
      const float* pelvis = &in.rest_joints[r * kJoints * 3];
      EXPECT_NEAR(t1[0] + pelvis[0], 0.0f, 1e-5f) << "segment " << s;
      EXPECT_NEAR(t1[2] + pelvis[2], 0.0f, 1e-5f) << "segment " << s;
      const float* root = &a.key_rotations[(uint64_t{s} * 2) * kJoints * 9];
      EXPECT_NEAR(root[2 * 3 + 2] / std::hypot(root[2], root[8]), 1.0f, 1e-5f)
          << "segment " << s << " does not face +z";
      EXPECT_NEAR(root[2], 0.0f, 1e-5f) << "segment " << s;
      // Back in the canonical frame: the keyframes as given (decoded).
      const bool approach = s < n;
      for (uint32_t k = 0; k < 2; ++k) {
        const float* given = approach && k == 0 ? &in.start[r * (6 * kJoints + 3)]
                                                : &in.goal_out[((approach || k == 0) ? r : n + r) * goal_stride];
        const Matrix3 want = runtime::rotation_from_6d(given);
        for (int i = 0; i < 9; ++i) {
          EXPECT_NEAR(a.rotations[(uint64_t{s} * 2 + k) * kJoints * 9 + i], want[i], 1e-5f) << "segment " << s;
        }
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(a.translations[(2 * s + k) * 3 + c], given[6 * kJoints + c], 1e-5f) << "segment " << s;
        }
      }
    }
  }
}

TOHO_BOTH_BACKENDS(RequestOpsTest);

// The validation is shared by both backends: the cpu one's messages are the Vulkan one's.
TEST(RequestOpsErrors, BadInputsAreNamed) {
  auto cpu = make_cpu_backend();
  const Tensor small = cpu->create_tensor(8);
  Tensor out = cpu->create_tensor(8);
  expect_error_containing(
      [&] {
        cpu->object_placement({1, 8, 10, 2}, {&small, &small, &out, &out});
      },
      "object_placement: sampler_row_stride 8 < 9");
  expect_error_containing(
      [&] {
        cpu->object_placement({1, 9, 10, 8}, {&small, &small, &out, &out});
      },
      "goal_t_column + 3 runs past goal_row_stride");
  expect_error_containing(
      [&] {
        cpu->segment_keyframes({1, kJoints, 100}, {&small, &small, &small, &out, &out, &out, &out});
      },
      "goal_row_stride 100 < 6 joints + 3");
  const std::vector<FramePiece> pieces = {{2, 0, 1}};
  expect_error_containing(
      [&] {
        cpu->segment_to_canonical({pieces, 1, 1, kJoints}, {&small, &small, &out, &out});
      },
      "piece 0 uses sequence 2 of 2");
}

}  // namespace
}  // namespace toho::testing
