#pragma once
// The request's canonical frame (docs/MODEL.md, "Conventions"): x_c = Y (x_w - o), Y a yaw turning
// the start facing to +z, o the start pelvis on the ground. Stages 1-5 run in it; the host turns
// what they make back to the world.
#include <array>

#include "toho/rotation.hpp"

namespace toho::runtime {

using Vec3 = std::array<float, 3>;

struct CanonicalFrame {
  float c = 1, s = 0;
  Vec3 origin{};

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
