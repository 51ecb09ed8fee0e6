// The checks and host-side derivations every motion export shares (export_input.hpp).
#include "runtime/export/export_input.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "toho/error.hpp"

namespace toho::exports {
namespace {

// On the bits, so that it vectorizes: an exponent of all ones is an infinity or a NaN. A
// std::isfinite loop was a twentieth of a batch run's time (the body's arrays are checked by
// every export of every request).
bool all_finite(const std::vector<float>& values) {
  uint32_t non_finite = 0;
  for (const float v : values) {
    const auto bits = std::bit_cast<uint32_t>(v);
    non_finite |= static_cast<uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  return non_finite == 0;
}

class Checker {
 public:
  explicit Checker(const std::filesystem::path& path) : where_(path.string() + ": ") {}

  [[noreturn]] void fail(const std::string& what) const { throw Error(where_ + what); }

  // A per-frame array of `per_frame` values each, finite.
  void frames(const char* field, const std::vector<float>& values, uint64_t frames, uint64_t per_frame) const {
    if (values.size() != frames * per_frame) {
      fail(std::string("motion.") + field + " has " + std::to_string(values.size()) + " values, expected " +
           std::to_string(frames) + " frames x " + std::to_string(per_frame));
    }
    if (!all_finite(values)) fail(std::string("motion.") + field + " holds a non-finite value");
  }

  void sized(const char* field, size_t actual, size_t expected) const {
    if (actual != expected) {
      fail(std::string(field) + " has " + std::to_string(actual) + " values, expected " + std::to_string(expected));
    }
  }

 private:
  std::string where_;
};

}  // namespace

void check_export_input(const std::filesystem::path& path, const MotionExportInput& input) {
  const Checker check(path);
  if (input.motion == nullptr) check.fail("no motion to export (MotionExportInput::motion is null)");
  if (input.body == nullptr) check.fail("no body model (MotionExportInput::body is null)");
  const GeneratedMotion& m = *input.motion;
  const BodyModel& body = *input.body;
  if (!m.error.empty()) check.fail("the motion was not generated: " + m.error);
  if (m.frames == 0) check.fail("the motion has no frames");

  const uint64_t n = m.frames;
  check.frames("time", m.time, n, 1);
  check.frames("tau", m.tau, n, 1);
  check.sized("motion.segment", m.segment.size(), n);
  check.frames("pose_6d", m.pose_6d, n, kBodyJoints * 6);
  check.frames("rotations", m.rotations, n, kBodyJoints * 9);
  check.frames("axis_angle", m.axis_angle, n, kBodyJoints * 3);
  check.frames("translation", m.translation, n, 3);
  check.frames("joints", m.joints, n, kBodyJoints * 3);
  check.frames("object_rotation", m.object_rotation, n, 9);
  check.frames("object_translation", m.object_translation, n, 3);
  if (!m.contacts.empty() && m.contacts.size() % n != 0) {
    check.fail("motion.contacts has " + std::to_string(m.contacts.size()) + " values, not a multiple of " +
               std::to_string(n) + " frames");
  }
  if (!all_finite(m.contacts)) check.fail("motion.contacts holds a non-finite value");
  const auto finite = [](float v) { return std::isfinite(v); };
  if (!std::all_of(m.final_object_rotation.begin(), m.final_object_rotation.end(), finite) ||
      !std::all_of(m.final_object_translation.begin(), m.final_object_translation.end(), finite)) {
    check.fail("motion.final_object_rotation or final_object_translation holds a non-finite value");
  }
  for (uint64_t f = 0; f < n; ++f) {
    if (m.segment[f] > 1) {
      check.fail("motion.segment[" + std::to_string(f) + "] is " + std::to_string(m.segment[f]) + ", not 0 or 1");
    }
  }
  try {
    (void)strictly_increasing_times(m.time);
  } catch (const Error& e) {
    check.fail(e.what());
  }

  if (!std::all_of(input.betas.begin(), input.betas.end(), finite)) {
    check.fail("betas hold a non-finite value");
  }

  const uint64_t v = body.vertex_count;
  if (v == 0) check.fail("body '" + body.name + "' has no vertices");
  if (body.shape_count == 0) check.fail("body '" + body.name + "' has no shape directions");
  check.sized("body.v_template", body.v_template.size(), v * 3);
  check.sized("body.shapedirs", body.shapedirs.size(), v * 3 * body.shape_count);
  check.sized("body.skin_weights", body.skin_weights.size(), v * kBodyJoints);
  check.sized("body.joint_template", body.joint_template.size(), size_t{kBodyJoints} * 3);
  check.sized("body.joint_shapedirs", body.joint_shapedirs.size(), size_t{kBodyJoints} * 3 * body.shape_count);
  check.sized("body.parents", body.parents.size(), kBodyJoints);
  if (body.faces.empty() || body.faces.size() % 3 != 0) check.fail("body.faces is not a list of triangles");
  if (std::any_of(body.faces.begin(), body.faces.end(), [&](uint32_t i) { return i >= v; })) {
    check.fail("body.faces indexes past the body's " + std::to_string(v) + " vertices");
  }
  if (!std::equal(body.parents.begin(), body.parents.end(), kSmplxParents.begin())) {
    check.fail("body '" + body.name + "' does not have the SMPL-X joint tree");
  }
  for (const auto* field :
       {&body.v_template, &body.shapedirs, &body.skin_weights, &body.joint_template, &body.joint_shapedirs}) {
    if (!all_finite(*field)) check.fail("body '" + body.name + "' holds a non-finite value");
  }

  if (input.support) {
    const SupportBox& box = *input.support;
    for (int axis = 0; axis < 3; ++axis) {
      if (!std::isfinite(box.min[axis]) || !std::isfinite(box.max[axis]) || box.min[axis] > box.max[axis]) {
        check.fail("support is not a box: each min must be finite and <= its max");
      }
    }
  }
  if (input.object != nullptr) {
    const ObjectShape& o = *input.object;
    const std::vector<float>& positions = o.is_point_cloud() ? o.points : o.vertices;
    if (positions.empty() || positions.size() % 3 != 0) check.fail("object '" + o.name + "' has no points");
    if (!all_finite(positions)) check.fail("object '" + o.name + "' holds a non-finite coordinate");
    if (o.triangles.size() % 3 != 0 ||
        std::any_of(o.triangles.begin(), o.triangles.end(), [&](uint32_t i) { return i >= o.vertex_count(); })) {
      check.fail("object '" + o.name + "' has a triangle indexing past its " + std::to_string(o.vertex_count()) +
                 " vertices");
    }
  }
}

void check_frame_rate(const std::filesystem::path& path, double frame_rate) {
  if (!(frame_rate > 0) || !std::isfinite(frame_rate)) {
    throw Error(path.string() + ": frame_rate must be finite and > 0, not " + std::to_string(frame_rate));
  }
}

ShapedBody shape_body(const BodyModel& body, const std::array<float, kBodyShapes>& betas) {
  const uint32_t shapes = std::min(body.shape_count, kBodyShapes);
  auto blend = [&](const std::vector<float>& base, const std::vector<float>& directions) {
    std::vector<float> out(base.size());
    for (size_t i = 0; i < base.size(); ++i) {
      double value = base[i];
      const float* row = directions.data() + i * body.shape_count;
      for (uint32_t s = 0; s < shapes; ++s) value += double{row[s]} * betas[s];
      out[i] = static_cast<float>(value);
    }
    return out;
  };
  return {blend(body.v_template, body.shapedirs), blend(body.joint_template, body.joint_shapedirs)};
}

std::vector<float> vertex_normals(const std::vector<float>& vertices, const std::vector<uint32_t>& triangles) {
  std::vector<double> sum(vertices.size(), 0.0);
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const uint32_t a = triangles[t], b = triangles[t + 1], c = triangles[t + 2];
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) {
      e1[k] = double{vertices[3 * b + k]} - vertices[3 * a + k];
      e2[k] = double{vertices[3 * c + k]} - vertices[3 * a + k];
    }
    // The cross product's length is twice the area: larger triangles weigh more.
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (const uint32_t v : {a, b, c}) {
      for (int k = 0; k < 3; ++k) sum[3 * v + k] += n[k];
    }
  }
  std::vector<float> out(vertices.size());
  for (size_t v = 0; v < vertices.size() / 3; ++v) {
    const double* s = &sum[3 * v];
    const double length = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (int k = 0; k < 3; ++k) {
      out[3 * v + k] = length > 1e-20 ? static_cast<float>(s[k] / length) : (k == 1 ? 1.0f : 0.0f);
    }
  }
  return out;
}

SkinInfluences top_skin_influences(const BodyModel& body, uint32_t count) {
  SkinInfluences out;
  out.per_vertex = count;
  out.joints.assign(uint64_t{body.vertex_count} * count, 0);
  out.weights.assign(uint64_t{body.vertex_count} * count, 0.0f);
  if (count == 0) throw Error("top_skin_influences: count must be at least 1");
  const uint32_t take = std::min<uint32_t>(count, kBodyJoints);
  std::vector<uint32_t> order(take);
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    const float* w = body.skin_weights.data() + uint64_t{v} * kBodyJoints;
    // The `count` largest, ties by joint index (the first `count` of a stable sort by weight):
    // one pass keeping them sorted, where a joint enters only past a strictly smaller weight.
    // Most weights are 0 and never enter (a partial sort per vertex was 5% of a batch run).
    uint32_t kept_count = 0;
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      if (kept_count == take && !(w[j] > w[order[take - 1]])) continue;
      uint32_t at = std::min(kept_count, take - 1);
      while (at > 0 && w[j] > w[order[at - 1]]) {
        order[at] = order[at - 1];
        --at;
      }
      order[at] = j;
      kept_count = std::min(kept_count + 1, take);
    }
    double kept = 0;
    uint32_t used = 0;
    for (; used < kept_count && w[order[used]] > 0; ++used) kept += w[order[used]];
    if (used == 0) throw Error("body '" + body.name + "': vertex " + std::to_string(v) + " has no skin weight");
    // The largest weight takes what rounding to float leaves, so that the float sum is 1.
    double rest = 0;
    for (uint32_t k = 1; k < used; ++k) {
      const float weight = static_cast<float>(w[order[k]] / kept);
      out.joints[uint64_t{v} * count + k] = static_cast<uint16_t>(order[k]);
      out.weights[uint64_t{v} * count + k] = weight;
      rest += weight;
    }
    out.joints[uint64_t{v} * count] = static_cast<uint16_t>(order[0]);
    out.weights[uint64_t{v} * count] = static_cast<float>(1.0 - rest);
  }
  return out;
}

}  // namespace toho::exports

namespace toho {

std::vector<float> strictly_increasing_times(std::span<const float> time) {
  std::vector<float> out(time.begin(), time.end());
  for (size_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(time[i])) throw Error("motion.time[" + std::to_string(i) + "] is not finite");
    if (i == 0) {
      if (time[0] < 0) throw Error("motion.time[0] is " + std::to_string(time[0]) + "; glTF times start at >= 0");
      continue;
    }
    // The caller's times are compared with the caller's times: a repeat may follow a nudged
    // value without being mistaken for a step back.
    if (time[i] < time[i - 1]) {
      throw Error("motion.time goes back at frame " + std::to_string(i) + " (" + std::to_string(time[i - 1]) +
                  " s, then " + std::to_string(time[i]) + " s)");
    }
    if (out[i] <= out[i - 1]) out[i] = std::nextafter(out[i - 1], INFINITY);
  }
  return out;
}

}  // namespace toho
