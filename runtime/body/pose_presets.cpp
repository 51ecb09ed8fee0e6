#include <string>

#include "toho/body.hpp"
#include "toho/body_pose.hpp"
#include "toho/error.hpp"
#include "toho/rotation.hpp"

namespace toho {
namespace {

void set(std::vector<float>& pose, uint32_t joint, AxisAngle axis_angle) {
  const Matrix3 r = rotation_from_axis_angle(axis_angle);
  std::copy(r.begin(), r.end(), pose.begin() + 9 * joint);
}

}  // namespace

std::vector<float> preset_pose(std::string_view name) {
  std::vector<float> pose;
  for (uint32_t j = 0; j < kBodyJoints; ++j) pose.insert(pose.end(), {1, 0, 0, 0, 1, 0, 0, 0, 1});
  if (name == "rest") return pose;
  if (name == "stand") {
    // The start pose of the procedural training data (python/toho_train/procedural/poses.py
    // STAND, the same numbers): arms hang beside the body, elbows and fingers a little bent.
    set(pose, 16, {0, 0, -1.25f});                                     // left_shoulder
    set(pose, 17, {0, 0, 1.25f});                                      // right_shoulder
    set(pose, 18, {0, -0.25f, 0});                                     // left_elbow
    set(pose, 19, {0, 0.25f, 0});                                      // right_elbow
    for (uint32_t j = 25; j <= 36; ++j) set(pose, j, {0, 0, -0.15f});  // left fingers
    for (uint32_t j = 40; j <= 51; ++j) set(pose, j, {0, 0, 0.15f});   // right fingers
    return pose;
  }
  if (name != "demo") throw Error("unknown pose '" + std::string(name) + "' (rest, stand, demo)");
  // Angles in the rest frame (y up, facing +z, left = +x): arms hang at about 60° below
  // horizontal, the right forearm reaches forward, the left knee and hip step forward.
  set(pose, 16, {0, 0, -1.05f});     // left_shoulder: arm down
  set(pose, 17, {0, 0, 1.05f});      // right_shoulder: arm down
  set(pose, 18, {0, -0.35f, 0});     // left_elbow: slight bend forward
  set(pose, 19, {0, 1.2f, 0});       // right_elbow: forearm forward
  set(pose, 1, {-0.45f, 0, 0});      // left_hip: thigh forward
  set(pose, 4, {0.7f, 0, 0});        // left_knee: shin back
  set(pose, 2, {0.15f, 0, 0});       // right_hip: a little back
  set(pose, 15, {0.15f, 0.25f, 0});  // head: looks down and to the left
  set(pose, 3, {0.08f, 0, 0});       // spine1: leans forward
  // Right fingers (40..51) curl toward the palm (-y): +z rotates -x toward -y.
  for (uint32_t j = 40; j <= 51; ++j) set(pose, j, {0, 0, 0.55f});
  for (uint32_t j = 52; j <= 54; ++j) set(pose, j, {0, -0.35f, 0.2f});  // right thumb closes in
  return pose;
}

}  // namespace toho
