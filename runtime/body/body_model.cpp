// Marker tables and the body model's invariants: every body, from a file or built in code,
// passes validate_body_model before anything runs on it.
#include <cmath>
#include <string>

#include "toho/body.hpp"
#include "toho/error.hpp"

namespace toho {

std::vector<uint32_t> MarkerTable::vertices() const {
  std::vector<uint32_t> out;
  out.reserve(kFixedMarkerNames.size() + extras.size());
  out.push_back(right_palm);
  out.insert(out.end(), right_fingertips.begin(), right_fingertips.end());
  out.insert(out.end(), foot_contacts.begin(), foot_contacts.end());
  for (const auto& extra : extras) out.push_back(extra.vertex);
  return out;
}

std::vector<std::string> MarkerTable::names() const {
  std::vector<std::string> out(kFixedMarkerNames.begin(), kFixedMarkerNames.end());
  for (const auto& extra : extras) out.push_back(extra.name);
  return out;
}

namespace {

[[noreturn]] void fail(const BodyModel& body, const std::string& what) {
  throw Error("body model '" + body.name + "': " + what);
}

void expect_size(const BodyModel& body, const char* field, size_t actual, size_t expected, const char* shape) {
  if (actual != expected) {
    fail(body, std::string(field) + " holds " + std::to_string(actual) + " values, expected " +
                   std::to_string(expected) + " (" + shape + ")");
  }
}

void expect_finite(const BodyModel& body, const char* field, const std::vector<float>& values) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) fail(body, std::string(field) + "[" + std::to_string(i) + "] is not finite");
  }
}

}  // namespace

void validate_body_model(const BodyModel& body) {
  const size_t v = body.vertex_count;
  const size_t k = body.shape_count;
  if (v == 0) fail(body, "no vertices");
  if (k < kBodyShapes) {
    fail(body, "has " + std::to_string(k) + " shape directions, the engine needs " + std::to_string(kBodyShapes));
  }
  expect_size(body, "v_template", body.v_template.size(), v * 3, "vertices x 3");
  expect_size(body, "shapedirs", body.shapedirs.size(), v * 3 * k, "vertices x 3 x shapes");
  if (!body.posedirs.empty()) {
    expect_size(body, "posedirs", body.posedirs.size(), v * 3 * kPoseFeatures, "vertices x 3 x 486");
  }
  expect_size(body, "skin_weights", body.skin_weights.size(), v * kBodyJoints, "vertices x 55");
  expect_size(body, "joint_template", body.joint_template.size(), size_t{kBodyJoints} * 3, "55 x 3");
  expect_size(body, "joint_shapedirs", body.joint_shapedirs.size(), size_t{kBodyJoints} * 3 * k, "55 x 3 x shapes");
  expect_size(body, "parents", body.parents.size(), kBodyJoints, "55");
  if (body.faces.empty() || body.faces.size() % 3 != 0) {
    fail(body, "faces holds " + std::to_string(body.faces.size()) + " indices, expected a non-zero multiple of 3");
  }
  for (size_t i = 0; i < body.faces.size(); ++i) {
    if (body.faces[i] >= v) {
      fail(body, "faces[" + std::to_string(i / 3) + "] names vertex " + std::to_string(body.faces[i]) + " of " +
                     std::to_string(v));
    }
  }
  expect_finite(body, "v_template", body.v_template);
  expect_finite(body, "shapedirs", body.shapedirs);
  expect_finite(body, "posedirs", body.posedirs);
  expect_finite(body, "skin_weights", body.skin_weights);
  expect_finite(body, "joint_template", body.joint_template);
  expect_finite(body, "joint_shapedirs", body.joint_shapedirs);
  if (body.parents[0] != -1)
    fail(body, "joint 0 (the root) has parent " + std::to_string(body.parents[0]) + ", not -1");
  for (uint32_t j = 1; j < kBodyJoints; ++j) {
    const int32_t p = body.parents[j];
    if (p < 0 || p >= static_cast<int32_t>(j)) {
      fail(body, "joint " + std::to_string(j) + " has parent " + std::to_string(p) +
                     "; parents must come before their children");
    }
  }
  // LBS adds the translation through the joint transforms, which is exact only when every
  // vertex's weights sum to 1 (SMPL-X's do, to about 1e-7).
  for (size_t i = 0; i < v; ++i) {
    double sum = 0.0;
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      const float w = body.skin_weights[i * kBodyJoints + j];
      if (w < 0.0f)
        fail(body, "skin_weights of vertex " + std::to_string(i) + " has a negative weight " + std::to_string(w));
      sum += w;
    }
    if (std::abs(sum - 1.0) > 1e-4) {
      fail(body, "skin_weights of vertex " + std::to_string(i) + " sum to " + std::to_string(sum) + ", not 1");
    }
  }
  const auto names = body.markers.names();
  const auto vertices = body.markers.vertices();
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (vertices[i] >= v) {
      fail(body, "marker '" + names[i] + "' names vertex " + std::to_string(vertices[i]) + " of " + std::to_string(v));
    }
  }
}

}  // namespace toho
