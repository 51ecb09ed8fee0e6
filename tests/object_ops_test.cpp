// The object ops on both backends: BPS against the PyTorch fixture, stage 4's object motion
// against known answers (rigid hands, reflections, degenerate marker sets). Vulkan against cpu:
// tests/op_parity_test.cpp.
#include <cmath>
#include <random>

#include "runtime/math/kabsch.hpp"
#include "tests/backend_fixture.hpp"
#include "tests/expect_close.hpp"
#include "tests/expect_error.hpp"
#include "weights_format/safetensors.hpp"

namespace toho::testing {
namespace {

std::vector<float> fixture(const std::string& name) {
  const weights::SafetensorsFile f(std::string(TOHO_SOURCE_DIR) + "/tests/fixtures/tiny_bps.safetensors");
  const auto* entry = f.find(name);
  if (entry == nullptr) throw Error("tiny_bps.safetensors has no tensor " + name);
  std::vector<float> values(entry->elements());
  weights::decode_to_f32(entry->dtype, f.bytes(*entry), values);
  return values;
}

using M3 = std::array<double, 9>;

M3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  double q[4] = {n(rng), n(rng), n(rng), n(rng)};
  const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& x : q) x /= len;
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
          2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
          2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
}

std::array<double, 3> rotate_point(const M3& r, const float* v) {
  return {r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
          r[6] * v[0] + r[7] * v[1] + r[8] * v[2]};
}

// Six hand markers (palm, five fingertips) of a plausible right hand, in metres.
std::vector<float> hand_markers() {
  return {0.00f, 0.00f,  0.00f, 0.04f, -0.02f, 0.06f,  0.09f, -0.01f, 0.02f,
          0.10f, -0.01f, 0.00f, 0.09f, -0.01f, -0.02f, 0.07f, -0.01f, -0.04f};
}

class ObjectOpsTest : public BackendTest {
 protected:
  // Runs object_motion over `frames` frames of one piece; returns (rotations, translations).
  std::pair<std::vector<float>, std::vector<float>> motion(const std::vector<float>& markers, uint32_t frames,
                                                           const std::vector<float>& touch_object) {
    const Tensor m = upload(markers), touch = upload(touch_object);
    Tensor rotations = backend_->create_tensor(frames * 9), translations = backend_->create_tensor(frames * 3);
    const std::vector<FramePiece> pieces = {{0, 0, frames}};
    backend_->object_motion({pieces, frames, 1, 6}, {&m, &touch, &rotations, &translations});
    return {download(rotations), download(translations)};
  }
};

TEST_P(ObjectOpsTest, BpsMatchesThePyTorchFixture) {
  const std::vector<float> points = fixture("points"), rotation = fixture("R_o"), basis = fixture("basis");
  const uint32_t n = static_cast<uint32_t>(points.size() / 3), k = static_cast<uint32_t>(basis.size() / 3);
  // Two requests (the second the same object), written at column 5 of rows of k + 9.
  std::vector<float> two_points(points), two_rotations(rotation);
  two_points.insert(two_points.end(), points.begin(), points.end());
  two_rotations.insert(two_rotations.end(), rotation.begin(), rotation.end());
  const Tensor p = upload(two_points), r = upload(two_rotations), b = upload(basis);
  Tensor out = backend_->create_tensor(2 * (k + 9));
  backend_->bps_encode({2, n, k, k + 9, 5}, {&p, &r, &b, &out});
  const std::vector<float> got = download(out), want = fixture("bps");
  for (uint32_t request = 0; request < 2; ++request) {
    expect_close(std::span(got).subspan(request * (k + 9) + 5, k), want, 1e-6f, 1e-5f,
                 "bps of request " + std::to_string(request));
    for (uint32_t c : {0u, 1u, 2u, 3u, 4u, k + 5, k + 8}) EXPECT_EQ(got[request * (k + 9) + c], 0.0f) << "column " << c;
  }
}

TEST_P(ObjectOpsTest, TheObjectMovesRigidlyWithARigidHand) {
  std::mt19937 rng(4);
  const uint32_t frames = 9;
  const std::vector<float> hand = hand_markers();
  std::vector<float> markers;
  std::vector<M3> truth;
  std::vector<std::array<double, 3>> shift;
  for (uint32_t f = 0; f < frames; ++f) {
    truth.push_back(f == 0 ? M3{1, 0, 0, 0, 1, 0, 0, 0, 1} : random_rotation(rng));
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    shift.push_back(f == 0 ? std::array<double, 3>{0, 0, 0} : std::array<double, 3>{u(rng), u(rng), u(rng)});
    for (int i = 0; i < 6; ++i) {
      const auto p = rotate_point(truth[f], &hand[3 * i]);
      for (int c = 0; c < 3; ++c) markers.push_back(static_cast<float>(p[c] + shift[f][c]));
    }
  }
  // The object at touch: rotated a little, 5 cm beside the palm.
  const M3 r1 = random_rotation(rng);
  std::vector<float> touch(r1.begin(), r1.end());
  touch.insert(touch.end(), {0.05f, -0.03f, 0.02f});
  const auto [rotations, translations] = motion(markers, frames, touch);
  for (uint32_t f = 0; f < frames; ++f) {
    // Every marker has the same coordinates in the object's frame as at touch: rot^T (v - t).
    for (int i = 0; i < 6; ++i) {
      double at_touch[3], now[3];
      for (int a = 0; a < 3; ++a) {
        at_touch[a] = now[a] = 0;
        for (int c = 0; c < 3; ++c) {
          at_touch[a] += touch[3 * c + a] * (markers[3 * i + c] - touch[9 + c]);
          now[a] += rotations[9 * f + 3 * c + a] * (markers[(6 * f + i) * 3 + c] - translations[3 * f + c]);
        }
      }
      for (int a = 0; a < 3; ++a) {
        ASSERT_NEAR(now[a], at_touch[a], 1e-4) << "frame " << f << " marker " << i << ": the hand slid on the object";
      }
    }
  }
}

TEST_P(ObjectOpsTest, ReflectedAndDegenerateMarkerSetsGiveProperRotations) {
  const std::vector<float> hand = hand_markers();
  std::vector<float> markers(hand);
  // Frame 1: the hand mirrored in x (no rotation maps one onto the other).
  for (int i = 0; i < 6; ++i) markers.insert(markers.end(), {-hand[3 * i], hand[3 * i + 1], hand[3 * i + 2]});
  // Frame 2: every marker at one point (a collapsed hand): the identity, carried by the centroid.
  for (int i = 0; i < 6; ++i) markers.insert(markers.end(), {0.3f, 0.2f, 0.1f});
  // Frame 3: all markers on one line.
  for (int i = 0; i < 6; ++i) markers.insert(markers.end(), {0.01f * static_cast<float>(i), 0.0f, 0.0f});
  const std::vector<float> touch = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0.0f, 0.0f, 0.0f};
  const auto [rotations, translations] = motion(markers, 4, touch);
  for (uint32_t f = 0; f < 4; ++f) {
    const float* r = &rotations[9 * f];
    for (int k = 0; k < 9; ++k) ASSERT_TRUE(std::isfinite(r[k])) << "frame " << f;
    const float det =
        r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
    EXPECT_NEAR(det, 1.0f, 1e-5f) << "frame " << f << " is not a proper rotation";
  }
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(rotations[18 + k], k % 4 == 0 ? 1.0f : 0.0f, 1e-6f) << "collapsed hand";
  float c1[3] = {0, 0, 0};
  for (int i = 0; i < 6; ++i)
    for (int c = 0; c < 3; ++c) c1[c] += hand[3 * i + c] / 6.0f;
  EXPECT_NEAR(translations[6], 0.3f - c1[0], 1e-6f);
  EXPECT_NEAR(translations[7], 0.2f - c1[1], 1e-6f);
  EXPECT_NEAR(translations[8], 0.1f - c1[2], 1e-6f);
}

TEST_P(ObjectOpsTest, BadInputsAreNamed) {
  const Tensor small = upload(std::vector<float>(12, 0.0f));
  Tensor out = backend_->create_tensor(64);
  expect_error_containing(
      [&] {
        backend_->bps_encode({1, 4, 60, 64, 8}, {&small, &small, &small, &out});
      },
      "bps_encode: columns 8..68 run past out_row_stride 64");
  expect_error_containing(
      [&] {
        backend_->bps_encode({1, 4, 60, 64, 0}, {&small, &small, &small, &out});
      },
      "operand 'basis'");
  const std::vector<FramePiece> pieces = {{0, 0, 2}};
  Tensor r = backend_->create_tensor(18), t = backend_->create_tensor(6);
  expect_error_containing(
      [&] {
        backend_->object_motion({pieces, 2, 1, 5}, {&small, &small, &r, &t});
      },
      "marker_stride 5 < 6");
  expect_error_containing(
      [&] {
        backend_->object_motion({pieces, 2, 1, 6}, {&small, &small, &r, &t});
      },
      "operand 'markers'");
}

TOHO_BOTH_BACKENDS(ObjectOpsTest);

}  // namespace
}  // namespace toho::testing
