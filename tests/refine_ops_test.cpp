// Stage 5's ops on both backends: refine_pose and attach_object against what they promise (pinned
// feet above the floor, the palm on the object, the object rigid in the wrist and at its target),
// on a walking procedural body over ragged pieces (tests/refine_scene.hpp); bad calls named.
// Vulkan against cpu: tests/op_parity_test.cpp.
#include <algorithm>
#include <cmath>
#include <random>

#include "runtime/ops/refine/refine_math.hpp"
#include "tests/backend_fixture.hpp"
#include "tests/expect_error.hpp"
#include "tests/refine_scene.hpp"
#include "toho/body_rig.hpp"

namespace toho::testing {
namespace {

constexpr uint32_t J = kBodyJoints;

struct Refined {
  std::vector<float> rotations, translations, plan, summary, object_rotations, object_translations;
  std::vector<float> joints, transforms, markers;  // the body posed again
};

// refine_pose, the body posed again, attach_object: all on `backend`.
Refined refine(Backend& backend, const RefineScene& s, RefineSettings settings = {}) {
  auto up = [&](std::span<const float> v) { return upload_to(backend, v); };
  auto down = [&](const Tensor& t) { return download_from(backend, t); };
  const Tensor joints = up(s.joints), transforms = up(s.transforms), markers = up(s.markers), contacts = up(s.contacts),
               time = up(s.time), touch = up(s.touch_objects), sampler = up(s.sampler_out),
               points = up(s.object_points);
  Tensor rotations = up(s.rotations), translations = up(s.translations);
  Tensor plan = backend.create_tensor(uint64_t{s.rows} * kRefinePlan);
  Tensor summary = backend.create_tensor(uint64_t{s.sequences} * kRefineSummary);
  RefinePoseParams params{s.pieces, s.rows, s.sequences, s.marker_stride, s.points, 9, {}, settings};
  backend.refine_pose(params, {&joints, &transforms, &markers, &contacts, &time, &touch, &sampler, &points, &rotations,
                               &translations, &plan, &summary});
  BodyRig rig(backend, procedural_body());
  const BodyShapes shapes = rig.shape(up(s.betas), s.sequences, false);
  std::vector<FramePiece> pieces, manipulation;
  for (const RefinePiece& p : s.pieces) {
    pieces.push_back({p.sequence, p.first_row, p.approach_rows + p.manipulation_rows});
    pieces.push_back({p.sequence, p.grid_first, 2 * p.grid_rows});
    if (p.manipulation_rows > 0)
      manipulation.push_back({p.sequence, p.first_row + p.approach_rows, p.manipulation_rows});
  }
  const BodyFrames posed = rig.pose(shapes, pieces, s.rows, rotations, translations);
  Tensor object_rotations = backend.create_tensor(uint64_t{s.rows} * 9);
  Tensor object_translations = backend.create_tensor(uint64_t{s.rows} * 3);
  backend.attach_object({manipulation, s.rows, s.sequences, 21},
                        {&posed.joints, &posed.transforms, &touch, &object_rotations, &object_translations});
  return {down(rotations),    down(translations),     down(plan),
          down(summary),      down(object_rotations), down(object_translations),
          down(posed.joints), down(posed.transforms), down(posed.markers)};
}

glm::vec3 at3(const std::vector<float>& v, uint64_t i) { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }

glm::mat3 wrist_rotation(const std::vector<float>& transforms, uint32_t row) {
  const float* t = &transforms[(uint64_t{row} * J + 21) * 12];
  return glm::mat3(glm::vec3(t[0], t[4], t[8]), glm::vec3(t[1], t[5], t[9]), glm::vec3(t[2], t[6], t[10]));
}

// Ragged pieces: a long walk, one frame of approach, no manipulation, one of manipulation.
const std::vector<std::pair<uint32_t, uint32_t>> kShape = {{45, 30}, {1, 17}, {23, 0}, {9, 1}};

class RefineOpsTest : public BackendTest {};

TEST_P(RefineOpsTest, PlantedFeetStayOnTheirPinsAndAboveTheFloor) {
  const RefineScene s = make_refine_scene(kShape);
  const Refined r = refine(*backend_, s);
  uint32_t planted = 0;
  for (const RefinePiece& p : s.pieces) {
    for (uint32_t i = 0; i < p.approach_rows + p.manipulation_rows; ++i) {
      const uint32_t row = p.first_row + i;
      for (uint32_t foot = 0; foot < 2; ++foot) {
        float lowest = 1e30f;
        for (uint32_t k = 0; k < 4; ++k)
          lowest = std::min(lowest, r.markers[(uint64_t{row} * s.marker_stride + 6 + 2 * k + foot) * 3 + 1]);
        EXPECT_GT(lowest, -2e-3f) << "row " << row << " foot " << foot << ": below the floor";
        const float* plan = &r.plan[uint64_t{row} * kRefinePlan + 4 * foot];
        if (plan[2] != 1.0f) continue;
        ++planted;
        const glm::vec3 ankle = at3(r.joints, uint64_t{row} * J + 7 + foot);
        EXPECT_NEAR(ankle.x, plan[0], 2e-3f) << "row " << row << " foot " << foot;
        EXPECT_NEAR(ankle.z, plan[1], 2e-3f) << "row " << row << " foot " << foot;
        // Within 5 mm: the sole's markers are skinned partly to the shin, which the knee's IK turns.
        EXPECT_NEAR(lowest, 0.0f, 5e-3f) << "row " << row << " foot " << foot << ": a planted foot is on the floor";
      }
    }
  }
  EXPECT_GT(planted, 20u) << "the scene should plant feet";
  // The summary counts the intervals it planted.
  EXPECT_GT(r.summary[6] + r.summary[7], 0.0f);
}

TEST_P(RefineOpsTest, ThePalmReachesTheObjectWhichIsRigidInTheWristAndEndsAtItsTarget) {
  const RefineScene s = make_refine_scene(kShape);
  const Refined r = refine(*backend_, s);
  uint32_t reachable = 0;
  for (const RefinePiece& p : s.pieces) {
    const std::string at = "piece " + std::to_string(p.sequence);
    if (p.manipulation_rows == 0) continue;
    const uint32_t touch = p.first_row + p.approach_rows, last = touch + p.manipulation_rows - 1;
    const glm::mat3 r_obj = runtime::from_rows(&s.touch_objects[12 * p.sequence]);
    const glm::vec3 t_obj = at3(s.touch_objects, 4 * p.sequence + 3);
    // The palm is on the nearest object point at touch.
    const glm::vec3 palm = at3(r.markers, uint64_t{touch} * s.marker_stride);
    float nearest = 1e30f;
    for (uint32_t k = 0; k < s.points; ++k) {
      nearest = std::min(nearest,
                         glm::length(r_obj * at3(s.object_points, uint64_t{p.sequence} * s.points + k) + t_obj - palm));
    }
    EXPECT_LT(nearest, 3e-3f) << at << ": the palm at touch";
    EXPECT_GT(r.summary[8 * p.sequence + 3], 0.02f) << at << ": there was a gap to close";
    // Rigid in the wrist: W_n^-1 O_n is the same every frame.
    glm::vec3 first_local(0.0f);
    for (uint32_t row = touch; row <= last; ++row) {
      const glm::mat3 w = wrist_rotation(r.transforms, row);
      const glm::vec3 local =
          glm::transpose(w) * (at3(r.object_translations, row) - at3(r.joints, uint64_t{row} * J + 21));
      if (row == touch) first_local = local;
      EXPECT_LT(glm::length(local - first_local), 1e-5f) << at << " row " << row << ": the object drifts in the wrist";
    }
    // At its touch frame the object is where it started; at the last frame, at stage 1's target.
    EXPECT_LT(glm::length(at3(r.object_translations, touch) - t_obj), 1e-5f) << at;
    if (p.manipulation_rows < 2) continue;
    const float* so = &s.sampler_out[9 * p.sequence];
    const glm::mat3 target_r = runtime::from_rows(runtime::rotation_from_6d(so + 3).data()) * r_obj;
    const glm::vec3 target_t = t_obj + glm::vec3(so[0], so[1], so[2]);
    // Where the wrist must be for that (the residual spread about the wrist, as refine_pose does):
    // reached within the arm's length, else the arm stretched straight towards it.
    const glm::vec3 gap(r.summary[8 * p.sequence], r.summary[8 * p.sequence + 1], r.summary[8 * p.sequence + 2]);
    const glm::vec3 p_1 = at3(s.joints, uint64_t{touch} * J + 21) + gap,
                    p_n = at3(s.joints, uint64_t{last} * J + 21) + gap;
    const glm::mat3 carry = wrist_rotation(s.transforms, last) * glm::transpose(wrist_rotation(s.transforms, touch));
    const glm::vec3 carried = carry * (t_obj - p_1) + p_n;
    const glm::vec3 wrist_wanted = target_t - target_r * glm::transpose(carry * r_obj) * (carried - p_n);
    const glm::vec3 shoulder = at3(r.joints, uint64_t{last} * J + 17), wrist = at3(r.joints, uint64_t{last} * J + 21);
    const float arm = glm::length(at3(s.joints, uint64_t{last} * J + 19) - at3(s.joints, uint64_t{last} * J + 17)) +
                      glm::length(at3(s.joints, uint64_t{last} * J + 21) - at3(s.joints, uint64_t{last} * J + 19));
    const glm::mat3 final_r = runtime::from_rows(&r.object_rotations[9 * uint64_t{last}]);
    EXPECT_LT(runtime::rotation_angle_degrees(target_r * glm::transpose(final_r)), 0.5f)
        << at << ": the final rotation";
    if (glm::length(wrist_wanted - shoulder) < 0.98f * arm) {
      ++reachable;
      EXPECT_LT(glm::length(at3(r.object_translations, last) - target_t), 3e-3f) << at << ": the final position";
    } else {
      EXPECT_GT(glm::length(wrist - shoulder), 0.99f * arm) << at << ": the arm is not stretched";
      EXPECT_LT(glm::length(glm::normalize(wrist - shoulder) - glm::normalize(wrist_wanted - shoulder)), 0.05f) << at;
    }
  }
}

TEST_P(RefineOpsTest, OffLeavesThePoseAsItIs) {
  const RefineScene s = make_refine_scene(kShape);
  RefineSettings off;
  off.feet = off.hand = false;
  const Refined r = refine(*backend_, s, off);
  EXPECT_EQ(r.rotations, s.rotations);
  EXPECT_EQ(r.translations, s.translations);
}

TEST_P(RefineOpsTest, BadCallsAreNamed) {
  const RefineScene s = make_refine_scene({{3, 2}});
  const Tensor joints = upload(s.joints), transforms = upload(s.transforms), markers = upload(s.markers),
               contacts = upload(s.contacts), time = upload(s.time), touch = upload(s.touch_objects),
               sampler = upload(s.sampler_out), points = upload(s.object_points);
  Tensor rotations = upload(s.rotations), translations = upload(s.translations);
  Tensor plan = backend_->create_tensor(uint64_t{s.rows} * kRefinePlan),
         summary = backend_->create_tensor(kRefineSummary);
  const RefinePoseOperands ops{&joints,  &transforms, &markers,   &contacts,     &time, &touch,
                               &sampler, &points,     &rotations, &translations, &plan, &summary};
  auto call = [&](RefinePoseParams p) { backend_->refine_pose(p, ops); };
  const RefinePoseParams good{s.pieces, s.rows, 1, s.marker_stride, s.points, 9, {}, {}};
  RefinePoseParams p = good;
  p.rig.wrist = 60;
  expect_error_containing([&] { call(p); }, "refine_pose: rig.wrist 60 is not a joint");
  p = good;
  p.marker_stride = 7;
  expect_error_containing([&] { call(p); }, "must lie within marker_stride 7");
  p = good;
  p.settings.contact_off = 0.9f;
  expect_error_containing([&] { call(p); }, "contact_off must not exceed contact_on");
  p = good;
  p.settings.blend_seconds = std::nanf("");
  expect_error_containing([&] { call(p); }, "settings.blend_seconds must be finite");
  const std::vector<RefinePiece> past = {{0, 19, 3, 2, 5, kSceneGrid}};
  p = good;
  p.pieces = past;
  expect_error_containing([&] { call(p); }, "piece 0 (rows 19..24) runs past the 21 rows");
  const std::vector<RefinePiece> grid_past = {{0, 0, 3, 2, 10, kSceneGrid}};
  p.pieces = grid_past;
  expect_error_containing([&] { call(p); }, "piece 0's plan grid (rows 10..26) runs past the 21 rows");
  const std::vector<RefinePiece> no_grid = {{0, 0, 3, 2, 5, 1}};
  p.pieces = no_grid;
  expect_error_containing([&] { call(p); }, "plan grid of fewer than 2 rows");
  RefinePoseOperands aliased = ops;
  aliased.plan = &rotations;
  expect_error_containing([&] { backend_->refine_pose(good, aliased); }, "two outputs share a tensor");
  Tensor small = backend_->create_tensor(4);
  const std::vector<FramePiece> manipulation = {{0, 3, 2}};
  expect_error_containing(
      [&] {
        backend_->attach_object({manipulation, s.rows, 1, 21}, {&joints, &transforms, &touch, &small, &translations});
      },
      "attach_object: operand 'rotations'");
}

TOHO_BOTH_BACKENDS(RefineOpsTest);

}  // namespace
}  // namespace toho::testing
