#pragma once
// Where the procedural body's 55 joints sit, as functions of the generator's knobs: the cage
// is built around them, and the model's joint template and joint shape directions are them.
// SMPL-X rest conventions: metres, y up, facing +z, the body's left toward +x, T-pose with
// palms down, the pelvis joint at the origin.
#include <array>
#include <cstdint>

#include "runtime/body/procedural/body_params.hpp"
#include "runtime/body/procedural/vec3.hpp"
#include "toho/body.hpp"

namespace toho::body::procedural {

// Joint ids (kSmplxJointNames order).
namespace joint {
inline constexpr uint32_t pelvis = 0, spine1 = 3, spine2 = 6, spine3 = 9, neck = 12, head = 15, jaw = 22;
inline constexpr uint32_t left_eye = 23, right_eye = 24;
}  // namespace joint

enum Finger : uint32_t { thumb = 0, index_finger = 1, middle_finger = 2, ring_finger = 3, pinky = 4 };
inline constexpr uint32_t kFingers = 5;

// The joints of one side; side 0 is the left (+x), side 1 the right.
struct SideJoints {
  uint32_t hip, knee, ankle, foot, collar, shoulder, elbow, wrist;
  std::array<uint32_t, kFingers> finger_base;  // joint 1 of each finger; joints 2 and 3 follow it
};
SideJoints side_joints(uint32_t side);
// +1 for the left side, -1 for the right: multiplies x.
inline double side_sign(uint32_t side) { return side == 0 ? 1.0 : -1.0; }

struct Skeleton {
  std::array<Vec3, kBodyJoints> joints;
  // The tip of each finger (beyond its third joint), [side][finger].
  std::array<std::array<Vec3, kFingers>, 2> fingertips;
  double floor_y = 0;       // the soles
  double torso_length = 1;  // pelvis-to-neck scale that leg_length trades against
};

// Joints before the stature scale; body_cage applies it to joints and cage alike.
Skeleton make_skeleton(const BodyParams& params);

// The fixed point of the stature scale: the floor under the template's pelvis.
inline constexpr double kTemplateFloorY = -0.96;
Vec3 apply_stature(const Vec3& p, double stature);

}  // namespace toho::body::procedural
