#pragma once
// Stage 5, refinement (docs/REFINEMENT.md): the networks' motion made physically cleaner, on
// the device, in the same submit as stages 1-4.
//   refine_pose    per request: the feet pinned while planted and kept above the floor (leg IK,
//                  pelvis lowered where the legs cannot reach), the right hand brought onto the
//                  object at the touch frame and carried to stage 1's target (arm IK)
//   attach_object  per manipulation frame: the object rigid in the right wrist's frame
#include <cstdint>
#include <span>

#include "toho/inr_ops.hpp"
#include "toho/tensor.hpp"

namespace toho {

// One request's frames: `approach_rows` rows from `first_row`, then `manipulation_rows` rows
// whose first is the touch frame; and its plan grid: `grid_rows` rows from `grid_first` at
// τ = i / (grid_rows - 1) of the approach, then as many of the manipulation (the touch frame
// is the approach's last and the manipulation's first). The plan is made on the grid, so that
// the refined motion is a function of time: any frames get the same refinement at the same τ.
// `sequence` indexes the per-request tensors.
struct RefinePiece {
  uint32_t sequence = 0;
  uint32_t first_row = 0;
  uint32_t approach_rows = 0;
  uint32_t manipulation_rows = 0;
  uint32_t grid_first = 0;
  uint32_t grid_rows = 0;  // per segment, at least 2
};

// The joints the refinement moves (SMPL-X ids by default) and where the markers it reads are.
struct RefineRig {
  uint32_t hip[2] = {1, 2}, knee[2] = {4, 5}, ankle[2] = {7, 8};    // left, right; a hip's parent is the root
  uint32_t arm_parent = 14, shoulder = 17, elbow = 19, wrist = 21;  // the right arm
  uint32_t palm_marker = 0;                                         // the right palm, in the marker rows
  uint32_t foot_marker_first = 6;  // 8 foot markers in contact-head order (left, right alternate)
};

// How the refinement decides and blends (seconds and metres; probabilities of the contact head).
struct RefineSettings {
  bool feet = true;
  bool hand = true;
  // A foot is planted from the frame where its contact probability reaches contact_on, its lowest
  // marker is below plant_height_on and its ankle moves slower than plant_speed_on, until the
  // probability falls below contact_off, the marker rises above plant_height_off or the ankle
  // moves faster than plant_speed_off (hysteresis). The height and speed tests are there because
  // a contact head may not tell stance from swing (the default model's reads 0.6-0.75 on both
  // feet all through its walks).
  float contact_on = 0.5f;
  float contact_off = 0.3f;
  float plant_height_on = 0.05f, plant_height_off = 0.08f;  // metres above the floor
  float plant_speed_on = 0.35f, plant_speed_off = 0.6f;     // metres per second, horizontal
  float blend_seconds = 0.25f;                              // the pin blends in and out over this time around a plant
  float reach_seconds = 0.5f;  // the hand's correction grows over the approach's last seconds
  float max_reach = 0.35f;     // a larger palm-to-surface gap at touch is corrected this far only
  float max_lean = 0.15f;      // the body moves at most this far towards a wrist target the arm cannot reach
  uint32_t plan_grid = 32;     // plan grid rows per segment (RefinePiece::grid_rows)
};

// For every piece, in order, on its plan grid:
//  1. planted intervals per foot (contact probability = sigmoid(logit), the foot's largest of its
//     four markers; with the height and speed tests of RefineSettings); each interval's pin is
//     the mean ankle position over it, and the foot keeps the rotation it had at the interval's
//     first frame, at the height where its lowest marker then touches y = 0;
//  2. per frame (the pin, weight and held rotation of the grid interpolated at its time), each
//     ankle's target: its pin with a weight 1 in the interval, falling smoothly to 0 over
//     blend_seconds outside it, and never lower than where the foot's lowest marker is at y = 0;
//     the pelvis goes down as far as the legs need to reach (at most 0.3 m);
//  3. the right hand: g = (nearest object point) - palm at the grid's touch frame (at most
//     max_reach long), added to the wrist over the approach's last reach_seconds and through the whole
//     manipulation; the object's final pose, carried rigidly by that wrist, is compared with
//     stage 1's target, and the residual rotation (about the wrist) and translation are spread
//     over the manipulation with smoothstep(τ);
//  4. where the wrist's target is beyond the arm, the body moves horizontally towards it by the
//     excess (at most max_lean; only with the feet on, whose IK keeps them where they were);
//  5. two-bone IK (hip-knee-ankle, shoulder-elbow-wrist) to those targets, the bend plane kept,
//     the ankles' and the wrist's world rotations kept (the wrist's turned by the residual).
// The frames' rotations and translations are updated in place (the grid's are not); rows no
// correction reaches are unchanged. `plan` gets per frame and grid row the pin, weight and held
// grid row of each foot.
// `summary` gets per sequence: g (3), |g|, the residual angle (degrees) and translation
// (metres) before the spread, the planted intervals of the left and right foot.
struct RefinePoseParams {
  std::span<const RefinePiece> pieces;
  uint32_t rows = 0;
  uint32_t sequences = 0;
  uint32_t marker_stride = 0;       // markers per row
  uint32_t object_points = 0;       // per sequence; 0: no reach correction
  uint32_t sampler_row_stride = 0;  // stage 1's rows: t_off (3), r_off (6D) first
  RefineRig rig;
  RefineSettings settings;
};
inline constexpr uint32_t kRefineSummary = 8;  // floats per sequence of RefinePoseOperands::summary
inline constexpr uint32_t kRefinePlan = 8;     // floats per row of RefinePoseOperands::plan

struct RefinePoseOperands {
  const Tensor* joints = nullptr;         // rows x 55 x 3, FK of the pose as it comes in
  const Tensor* transforms = nullptr;     // rows x 55 x 12 (their rotations are the joints' world ones)
  const Tensor* markers = nullptr;        // rows x marker_stride x 3
  const Tensor* contacts = nullptr;       // rows x 8 contact logits
  const Tensor* time = nullptr;           // rows, seconds from the request's start
  const Tensor* touch_objects = nullptr;  // sequences x 12: the object's initial rotation (9), translation (3)
  const Tensor* sampler_out = nullptr;    // sequences x sampler_row_stride
  const Tensor* object_points = nullptr;  // sequences x object_points x 3, object-local (when object_points > 0)
  Tensor* rotations = nullptr;            // rows x 55 x 9, local, updated
  Tensor* translations = nullptr;         // rows x 3, updated
  Tensor* plan = nullptr;                 // rows x kRefinePlan: per foot pin x, z, weight, held row + 1
  Tensor* summary = nullptr;              // sequences x kRefineSummary
};

// For each piece (a manipulation: its first row is the touch frame 1), with W = the wrist's
// world transform (rotation from `transforms`, position from `joints`):
//   rot_n = W_n.R W_1.R^T rot_1 (projected onto the rotations through its quaternion),
//   t_n = W_n.R W_1.R^T (t_1 - W_1.p) + W_n.p.
struct AttachObjectParams {
  std::span<const FramePiece> pieces;
  uint32_t rows = 0;
  uint32_t sequences = 0;
  uint32_t wrist = 21;
};
struct AttachObjectOperands {
  const Tensor* joints = nullptr;         // rows x 55 x 3
  const Tensor* transforms = nullptr;     // rows x 55 x 12
  const Tensor* touch_objects = nullptr;  // sequences x 12
  Tensor* rotations = nullptr;            // rows x 9
  Tensor* translations = nullptr;         // rows x 3
};

}  // namespace toho
