#pragma once
// The inputs of one refine_pose call, made on the cpu backend: every piece a body walking
// forward at 0.6 m/s for its approach, then standing, its feet between 1 cm below and 3 cm
// above the floor, with a smooth wobble on the legs and the right arm. Shared by the refine
// tests and the op parity table, which need inputs where stage 5 has something to do.
#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "tests/backend_fixture.hpp"
#include "toho/body_pose.hpp"
#include "toho/body_rig.hpp"
#include "toho/rotation.hpp"
#include "toho/tau_schedule.hpp"

namespace toho::testing {

struct RefineScene {
  std::vector<RefinePiece> pieces;
  uint32_t rows = 0, sequences = 0, marker_stride = 0, points = 40;
  std::vector<float> rotations, translations, joints, transforms, markers, contacts, time, touch_objects, sampler_out,
      object_points, betas;
};

inline constexpr uint32_t kSceneGrid = 8;  // plan grid rows per segment

// One piece per (approach rows, manipulation rows) of `shape`; the plan grids follow the frames.
inline RefineScene make_refine_scene(const std::vector<std::pair<uint32_t, uint32_t>>& shape) {
  RefineScene s;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const std::vector<float> stand = preset_pose("stand");
  std::vector<std::pair<float, uint32_t>> frames;  // (time, piece) of every row: the frames, then the grids
  std::vector<float> approach_seconds;
  for (const auto& [approach, manipulation] : shape) {
    // The frames at 30 fps: the approach's from 0, the manipulation's from the touch at approach / 30 s.
    const float da = static_cast<float>(approach) / 30.0f;
    approach_seconds.push_back(da);
    s.pieces.push_back({s.sequences, s.rows, approach, manipulation, 0, kSceneGrid});
    for (uint32_t i = 0; i < approach; ++i) frames.push_back({static_cast<float>(i) / 30.0f, s.sequences});
    for (uint32_t i = 0; i < manipulation; ++i) frames.push_back({da + static_cast<float>(i) / 30.0f, s.sequences});
    s.rows += approach + manipulation;
    ++s.sequences;
  }
  for (RefinePiece& p : s.pieces) {
    p.grid_first = s.rows;
    const float da = approach_seconds[p.sequence];
    const float dm = static_cast<float>(std::max(p.manipulation_rows, 2u) - 1) / 30.0f;
    for (float tau : tau_uniform(kSceneGrid)) frames.push_back({tau * da, p.sequence});
    for (float tau : tau_uniform(kSceneGrid)) frames.push_back({da + tau * dm, p.sequence});
    s.rows += 2 * kSceneGrid;
  }
  std::vector<float> phase, lift;
  for (uint32_t q = 0; q < s.sequences; ++q) {
    phase.push_back(3.0f * u(rng));
    lift.push_back(0.01f + 0.02f * u(rng));
    s.betas.resize(uint64_t{q + 1} * kBodyShapes, 0.0f);
    s.betas[uint64_t{q} * kBodyShapes] = 0.5f * u(rng);
  }
  // Every row a function of its time: the same pose at the same time, frame or grid.
  for (const auto& [t, q] : frames) {
    s.time.push_back(t);
    std::vector<float> pose = stand;
    for (uint32_t j : {1u, 2u, 4u, 5u, 17u, 19u, 21u}) {
      const Matrix3 wobble = rotation_from_axis_angle({0.15f * std::sin(4.0f * t + phase[q] + static_cast<float>(j)),
                                                       0.0f, 0.1f * std::cos(3.0f * t + static_cast<float>(j))});
      std::copy(wobble.begin(), wobble.end(), pose.begin() + 9 * j);
    }
    s.rotations.insert(s.rotations.end(), pose.begin(), pose.end());
    const float walked = 0.6f * std::min(t, approach_seconds[q]);
    s.translations.insert(s.translations.end(), {0.02f * std::sin(t + phase[q]), lift[q], walked});
    for (int k = 0; k < 8; ++k) s.contacts.push_back(3.0f * std::sin(2.0f * t + phase[q] + static_cast<float>(k)));
  }
  // Joints, transforms and markers of those frames.
  auto cpu = make_cpu_backend();
  BodyRig rig(*cpu, procedural_body());
  auto up = [&](std::span<const float> v) { return upload_to(*cpu, v); };
  auto down = [&](const Tensor& t) { return download_from(*cpu, t); };
  const BodyShapes shapes = rig.shape(up(s.betas), s.sequences, false);
  std::vector<FramePiece> pieces;
  for (const RefinePiece& p : s.pieces) {
    if (p.approach_rows + p.manipulation_rows > 0)
      pieces.push_back({p.sequence, p.first_row, p.approach_rows + p.manipulation_rows});
    pieces.push_back({p.sequence, p.grid_first, 2 * p.grid_rows});
  }
  const BodyFrames posed = rig.pose(shapes, pieces, s.rows, up(s.rotations), up(s.translations));
  s.joints = down(posed.joints);
  s.transforms = down(posed.transforms);
  s.markers = down(posed.markers);
  s.marker_stride = rig.marker_count();
  // An object 4-8 cm from the palm at the touch frame, a cloud of 40 points within 3 cm; its
  // target 20 cm up, 15 cm inwards, 10 cm ahead and 20 degrees turned.
  for (const RefinePiece& p : s.pieces) {
    const uint32_t touch = p.grid_first + p.grid_rows;  // the grid's touch frame
    const float* palm = &s.markers[uint64_t{touch} * s.marker_stride * 3];
    const Matrix3 r = rotation_from_axis_angle({0.2f * u(rng), 0.5f * u(rng), 0.1f * u(rng)});
    s.touch_objects.insert(s.touch_objects.end(), r.begin(), r.end());
    s.touch_objects.insert(s.touch_objects.end(), {palm[0] + 0.05f, palm[1] - 0.02f, palm[2] + 0.03f});
    for (uint32_t k = 0; k < 3 * s.points; ++k) s.object_points.push_back(0.03f * u(rng));
    const Matrix3 off = rotation_from_axis_angle({0.0f, 0.35f, 0.0f});
    const auto off6 = rot6d_from_rotation(off);
    s.sampler_out.insert(s.sampler_out.end(), {0.15f, 0.2f, 0.1f});
    s.sampler_out.insert(s.sampler_out.end(), off6.begin(), off6.end());
  }
  return s;
}

}  // namespace toho::testing
