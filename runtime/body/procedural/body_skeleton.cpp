#include "runtime/body/procedural/body_skeleton.hpp"

namespace toho::body::procedural {
namespace {

// Template proportions of a 1.70 m adult, from SMPL's neutral joints: hip joints 9 cm below the
// pelvis, thigh 41 cm, shank 39 cm, ankle 7 cm above the sole; shoulders 18 cm out, upper arm
// 26 cm, forearm 25 cm; crown 74 cm above the pelvis.
constexpr double kThigh = 0.41, kShank = 0.39, kAnkleHeight = 0.07;
constexpr double kNeckHeight = 0.49;  // pelvis to the neck joint, what leg_length trades against

struct FingerShape {
  double base_x, base_z;  // joint 1 from the wrist
  double spread;          // degrees toward +z (the thumb side)
  double lengths[3];      // joint 1 -> 2 -> 3 -> tip
};
// Index, middle, ring, pinky: bases spread over the palm's distal edge, 2.3 cm apart.
constexpr FingerShape kFingerShapes[4] = {
    {0.088, 0.0345, 7.0, {0.039, 0.024, 0.022}},
    {0.090, 0.0115, 2.5, {0.043, 0.027, 0.024}},
    {0.089, -0.0115, -2.5, {0.040, 0.026, 0.023}},
    {0.085, -0.0345, -8.0, {0.032, 0.020, 0.021}},
};

}  // namespace

SideJoints side_joints(uint32_t side) {
  if (side == 0) return {1, 4, 7, 10, 13, 16, 18, 20, {37, 25, 28, 34, 31}};
  return {2, 5, 8, 11, 14, 17, 19, 21, {52, 40, 43, 49, 46}};
}

Vec3 apply_stature(const Vec3& p, double stature) {
  const Vec3 fixed{0, kTemplateFloorY, 0};
  return fixed + (p - fixed) * stature;
}

Skeleton make_skeleton(const BodyParams& params) {
  Skeleton s;
  auto& j = s.joints;
  // Longer legs lower the feet; the torso gives the same length back so the stature holds.
  const double leg_gain = (params.leg_length - 1.0) * (kThigh + kShank);
  const double torso = 1.0 - leg_gain / kNeckHeight;
  s.torso_length = torso;
  j[joint::pelvis] = {0, 0, 0};
  j[joint::spine1] = {0, 0.105 * torso, -0.015};
  j[joint::spine2] = {0, 0.235 * torso, -0.005};
  j[joint::spine3] = {0, 0.300 * torso, 0.0};
  j[joint::neck] = {0, kNeckHeight * torso, -0.03};
  j[joint::head] = j[joint::neck] + Vec3{0, 0.07, 0.035};
  const double hs = params.head_size;
  j[joint::jaw] = j[joint::head] + Vec3{0, -0.005, 0.018} * hs;
  j[joint::left_eye] = j[joint::head] + Vec3{0.032, 0.068, 0.075} * hs;
  j[joint::right_eye] = j[joint::head] + Vec3{-0.032, 0.068, 0.075} * hs;

  const double hf = params.hand_foot_size, al = params.arm_length, ll = params.leg_length;
  for (uint32_t side = 0; side < 2; ++side) {
    const SideJoints id = side_joints(side);
    const double sx = side_sign(side);
    j[id.hip] = {sx * 0.075 * params.hip_width, -0.09, -0.01};
    j[id.knee] = j[id.hip] + Vec3{sx * 0.012, -kThigh * ll, 0.012};
    j[id.ankle] = j[id.knee] + Vec3{sx * -0.004, -kShank * ll, -0.035};
    j[id.foot] = j[id.ankle] + Vec3{sx * 0.022 * hf, -0.05, 0.135 * hf};
    j[id.collar] = {sx * 0.075 * params.shoulder_width, 0.41 * torso, -0.012};
    j[id.shoulder] = {sx * 0.178 * params.shoulder_width, 0.415 * torso, -0.025};
    j[id.elbow] = j[id.shoulder] + Vec3{sx * 0.26, 0, -0.012} * al;
    j[id.wrist] = j[id.elbow] + Vec3{sx * 0.25, 0, -0.004} * al;
    const Vec3 wrist = j[id.wrist];

    for (uint32_t f = 0; f < 4; ++f) {
      const FingerShape& shape = kFingerShapes[f];
      const Vec2 cs = cos_sin(shape.spread * kDegree);
      const Vec3 dir{sx * cs.x, 0, cs.y};
      const uint32_t base = id.finger_base[f + 1];
      j[base] = wrist + Vec3{sx * shape.base_x, -0.002, shape.base_z} * hf;
      j[base + 1] = j[base] + dir * (shape.lengths[0] * hf);
      j[base + 2] = j[base + 1] + dir * (shape.lengths[1] * hf);
      s.fingertips[side][f + 1] = j[base + 2] + dir * (shape.lengths[2] * hf);
    }
    // The thumb leaves the palm near the wrist, pointing forward, a little out and down.
    const uint32_t t = id.finger_base[thumb];
    const Vec3 d1 = normalized({sx * 0.70, -0.18, 0.69}), d2 = normalized({sx * 0.62, -0.15, 0.77});
    j[t] = wrist + Vec3{sx * 0.026, -0.010, 0.024} * hf;
    j[t + 1] = j[t] + d1 * (0.040 * hf);
    j[t + 2] = j[t + 1] + d2 * (0.031 * hf);
    s.fingertips[side][thumb] = j[t + 2] + d2 * (0.025 * hf);
  }
  s.floor_y = j[side_joints(0).ankle].y - kAnkleHeight;
  return s;
}

}  // namespace toho::body::procedural
