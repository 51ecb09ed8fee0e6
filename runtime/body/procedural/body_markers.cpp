#include "runtime/body/procedural/body_markers.hpp"

#include <functional>
#include <limits>
#include <string>

#include "toho/error.hpp"

namespace toho::body::procedural {
namespace {

// The vertex with the highest score among those `accept` lets through; ties keep the lowest id.
uint32_t best_vertex(const SkinnedSurface& s, const std::function<bool(uint32_t)>& accept,
                     const std::function<double(uint32_t)>& score, const char* what) {
  uint32_t best = UINT32_MAX;
  double best_score = -std::numeric_limits<double>::infinity();
  for (uint32_t v = 0; v < s.positions.size(); ++v) {
    if (!accept(v)) continue;
    const double value = score(v);
    if (value > best_score) best = v, best_score = value;
  }
  if (best == UINT32_MAX) throw Error(std::string("procedural body: no vertex fits the marker ") + what);
  return best;
}

double weight(const SkinnedSurface& s, uint32_t v, uint32_t joint) {
  return s.weights[size_t{v} * kBodyJoints + joint];
}

}  // namespace

MarkerTable find_markers(const SkinnedSurface& s, const Skeleton& skeleton) {
  MarkerTable table;
  const auto& j = skeleton.joints;
  constexpr uint32_t right = 1;
  const SideJoints r = side_joints(right);

  // Fingertips: the vertex furthest along the last bone among those the third joint mostly moves.
  for (uint32_t f = 0; f < kFingers; ++f) {
    const uint32_t third = r.finger_base[f] + 2;
    const Vec3 from = j[third], along = normalized(skeleton.fingertips[right][f] - from);
    table.right_fingertips[f] = best_vertex(
        s, [&](uint32_t v) { return weight(s, v, third) > 0.5; },
        [&](uint32_t v) { return dot(s.positions[v] - from, along); }, "right fingertip");
  }

  // Palm: on the palmar (downward) surface halfway from the wrist to the middle finger's base,
  // among vertices only the wrist moves, so that bending any finger leaves it in place.
  const Vec3 wrist = j[r.wrist], middle_base = j[r.finger_base[middle_finger]];
  const Vec3 palm_center = lerp(wrist, middle_base, 0.5) - Vec3{0, 0.03, 0};
  table.right_palm = best_vertex(
      s,
      [&](uint32_t v) {
        if (s.normals[v].y > -0.7 || weight(s, v, r.wrist) <= 0) return false;
        for (uint32_t k = 0; k < kBodyJoints; ++k) {
          if (k != r.wrist && weight(s, v, k) != 0) return false;
        }
        return true;
      },
      [&](uint32_t v) { return -norm(s.positions[v] - palm_center); }, "right palm");

  // Soles: downward-facing vertices near the floor under each foot, nearest (in plan) to the
  // heel, the big toe, the small toe and the ball.
  enum Spot { heel, big_toe, small_toe, ball };
  for (uint32_t side = 0; side < 2; ++side) {
    const SideJoints id = side_joints(side);
    const double sx = side_sign(side);
    const Vec3 ankle = j[id.ankle], toe_base = j[id.foot];
    const Vec3 spots[4] = {
        {ankle.x, 0, ankle.z - 0.045},
        {toe_base.x - sx * 0.030, 0, toe_base.z + 0.045},
        {toe_base.x + sx * 0.030, 0, toe_base.z + 0.030},
        {toe_base.x - sx * 0.005, 0, toe_base.z},
    };
    for (uint32_t spot = heel; spot <= ball; ++spot) {
      const Vec3 target = spots[spot];
      table.foot_contacts[2 * spot + side] = best_vertex(
          s,
          [&](uint32_t v) {
            const Vec3& p = s.positions[v];
            return s.normals[v].y < -0.7 && p.y < skeleton.floor_y + 0.02 && p.x * sx > 0;
          },
          [&](uint32_t v) {
            const Vec3& p = s.positions[v];
            return -((p.x - target.x) * (p.x - target.x) + (p.z - target.z) * (p.z - target.z));
          },
          "sole");
    }
  }
  return table;
}

}  // namespace toho::body::procedural
