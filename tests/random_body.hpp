#pragma once
// A small random body model with every feature the engine supports (pose correctives, up to
// 6 influences per vertex), for kernel tests that must not depend on one particular mesh.
#include <algorithm>
#include <numeric>
#include <random>

#include "toho/body.hpp"

namespace toho::testing {

inline BodyModel random_body(uint32_t vertex_count, uint32_t seed, bool correctives = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  BodyModel body;
  body.name = "random test body";
  body.gender = "neutral";
  body.vertex_count = vertex_count;
  body.shape_count = kBodyShapes;
  body.parents.assign(kSmplxParents.begin(), kSmplxParents.end());
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    for (int c = 0; c < 3; ++c) body.joint_template.push_back(0.5f * u(rng));
  }
  for (uint32_t i = 0; i < kBodyJoints * 3 * kBodyShapes; ++i) body.joint_shapedirs.push_back(0.02f * u(rng));
  for (uint32_t v = 0; v < vertex_count; ++v) {
    for (int c = 0; c < 3; ++c) body.v_template.push_back(0.6f * u(rng));
  }
  for (uint32_t i = 0; i < vertex_count * 3 * kBodyShapes; ++i) body.shapedirs.push_back(0.02f * u(rng));
  if (correctives) {
    for (uint64_t i = 0; i < uint64_t{vertex_count} * 3 * kPoseFeatures; ++i) body.posedirs.push_back(0.01f * u(rng));
  }
  // 1 to 6 joints per vertex, weights normalized in double so that they sum to 1 in float.
  body.skin_weights.assign(size_t{vertex_count} * kBodyJoints, 0.0f);
  std::vector<uint32_t> joints(kBodyJoints);
  std::iota(joints.begin(), joints.end(), 0u);
  for (uint32_t v = 0; v < vertex_count; ++v) {
    std::shuffle(joints.begin(), joints.end(), rng);
    const uint32_t count = 1 + v % 6;
    double sum = 0;
    std::vector<double> w(count);
    for (auto& x : w) sum += (x = 0.1 + 0.5 * (1.0 + u(rng)));
    for (uint32_t i = 0; i < count; ++i)
      body.skin_weights[size_t{v} * kBodyJoints + joints[i]] = static_cast<float>(w[i] / sum);
  }
  for (uint32_t t = 0; t + 2 < vertex_count; ++t) body.faces.insert(body.faces.end(), {t, t + 1, t + 2});
  body.markers.right_palm = 1;
  for (uint32_t i = 0; i < 5; ++i) body.markers.right_fingertips[i] = (7 * i + 3) % vertex_count;
  for (uint32_t i = 0; i < 8; ++i) body.markers.foot_contacts[i] = (11 * i + 5) % vertex_count;
  body.markers.extras.push_back({"nose", vertex_count - 1});
  return body;
}

}  // namespace toho::testing
