#pragma once
// The request's canonical frame (docs/MODEL.md, "Conventions"): x_c = Y (x_w - o), Y a yaw turning
// the start facing to +z, o the start pelvis on the ground. Stages 1-5 run in it; the host turns
// what they make back to the world.
#include <array>
#include <cmath>

#include "toho/rotation.hpp"

namespace toho::runtime {

using Vec3 = std::array<float, 3>;

struct CanonicalFrame {
  float c = 1, s = 0;
  Vec3 origin{};

  // The frame of a start whose root rotation (world) is `root` and whose pelvis (world) is at
  // `start_pelvis`: facing along the root's z axis on the ground, no turn where that is vertical.
  static CanonicalFrame of_start(const Matrix3& root, const Vec3& start_pelvis) {
    CanonicalFrame f;
    const float fx = root[2], fz = root[8], len = std::sqrt(fx * fx + fz * fz);
    f.c = len > 1e-6f ? fz / len : 1.0f;
    f.s = len > 1e-6f ? fx / len : 0.0f;
    f.origin = {start_pelvis[0], 0.0f, start_pelvis[2]};
    return f;
  }

  // Y v and Y^T v: directions, or positions relative to the origin.
  Vec3 to_canonical(Vec3 v) const { return {c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]}; }
  Vec3 to_world(Vec3 v) const { return {c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]}; }
  // Y · R (to canonical) or Y^T · R (to world), R row-major.
  Matrix3 rotate(const Matrix3& r, bool to_world) const {
    Matrix3 out = r;
    const float sn = to_world ? -s : s;
    for (int col = 0; col < 3; ++col) {
      out[col] = c * r[col] - sn * r[6 + col];
      out[6 + col] = sn * r[col] + c * r[6 + col];
    }
    return out;
  }
};

}  // namespace toho::runtime
