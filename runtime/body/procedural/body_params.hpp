#pragma once
// The knobs of the procedural body generator. The default values give the template body; each
// shape direction is the generator's change for one standard deviation of one knob.
#include <cstdint>

#include "toho/body.hpp"

namespace toho::body::procedural {

struct BodyParams {
  double stature = 1.0;         // uniform scale about the floor under the pelvis
  double girth = 1.0;           // cross-section scale: full on the torso, less on limbs and head
  double leg_length = 1.0;      // hip-knee-ankle scale; the torso shortens to keep the stature
  double shoulder_width = 1.0;  // collar and shoulder spread, upper torso width
  double hip_width = 1.0;       // hip joint spread, pelvis width
  double arm_length = 1.0;      // shoulder-elbow-wrist scale
  double belly = 0.0;           // metres the belly grows forward
  double chest = 0.0;           // metres the chest grows forward (and half that sideways)
  double head_size = 1.0;       // head scale about the head joint
  double hand_foot_size = 1.0;  // hands about the wrists, feet (in plan) about the ankles
};

// One standard deviation of each knob, in shape direction order.
inline BodyParams shape_step(uint32_t direction) {
  BodyParams p;
  switch (direction) {
    case 0:
      p.stature += 0.04;
      break;
    case 1:
      p.girth += 0.08;
      break;
    case 2:
      p.leg_length += 0.05;
      break;
    case 3:
      p.shoulder_width += 0.06;
      break;
    case 4:
      p.hip_width += 0.07;
      break;
    case 5:
      p.arm_length += 0.05;
      break;
    case 6:
      p.belly += 0.025;
      break;
    case 7:
      p.chest += 0.02;
      break;
    case 8:
      p.head_size += 0.06;
      break;
    case 9:
      p.hand_foot_size += 0.07;
      break;
    default:
      break;
  }
  return p;
}
static_assert(kBodyShapes == 10, "shape_step names ten directions");

}  // namespace toho::body::procedural
