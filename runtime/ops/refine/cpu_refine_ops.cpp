// Stage 5 on the host: the same steps as kernels/refine/refine_pose.comp and attach_object.comp, one
// request (or one manipulation frame) per loop iteration.
#include "runtime/ops/refine/cpu_refine_ops.hpp"

#include <algorithm>
#include <cmath>

#include "runtime/ops/refine/refine_math.hpp"
#include "toho/body.hpp"

namespace toho::runtime {
namespace {

constexpr uint32_t J = kBodyJoints;

float smoothstep(float x) { return smoothstep01(std::clamp(x, 0.0f, 1.0f)); }

// The FK outputs of joint j at a row: its world position, and the rotation part of its
// 3x4 row-major skinning transform (the joint's world rotation).
glm::vec3 joint_position(const float* joints, uint32_t row, uint32_t j) {
  const float* v = joints + (uint64_t{row} * J + j) * 3;
  return {v[0], v[1], v[2]};
}
glm::mat3 joint_world_rotation(const float* transforms, uint32_t row, uint32_t j) {
  const float* t = transforms + (uint64_t{row} * J + j) * 12;
  return glm::mat3(glm::vec3(t[0], t[4], t[8]), glm::vec3(t[1], t[5], t[9]), glm::vec3(t[2], t[6], t[10]));
}

// One request's frames, read and written through the kernel's accessors.
struct RequestView {
  const RefinePoseParams& p;
  const RefinePoseArrays& a;

  glm::vec3 joint(uint32_t row, uint32_t j) const { return joint_position(a.joints, row, j); }
  glm::mat3 world_rotation(uint32_t row, uint32_t j) const { return joint_world_rotation(a.transforms, row, j); }
  glm::vec3 marker(uint32_t row, uint32_t i) const {
    const float* v = a.markers + (uint64_t{row} * p.marker_stride + i) * 3;
    return {v[0], v[1], v[2]};
  }
  void store_local(uint32_t row, uint32_t j, const glm::mat3& m) const {
    to_rows(m, a.rotations + (uint64_t{row} * J + j) * 9);
  }
  float* plan(uint32_t row, uint32_t foot) const { return a.plan + uint64_t{row} * kRefinePlan + 4 * foot; }
  float foot_contact(uint32_t row, uint32_t foot) const {
    float prob = 0.0f;
    for (uint32_t k = 0; k < 4; ++k) {
      prob = std::max(prob, 1.0f / (1.0f + std::exp(-a.contacts[uint64_t{row} * 8 + 2 * k + foot])));
    }
    return prob;
  }
  float lowest_foot_marker(uint32_t row, uint32_t foot) const {
    float y = 1e30f;
    for (uint32_t k = 0; k < 4; ++k) y = std::min(y, marker(row, p.rig.foot_marker_first + 2 * k + foot).y);
    return y;
  }
};

float ankle_speed(const RequestView& v, uint32_t first, uint32_t rows, uint32_t i, uint32_t ankle) {
  uint32_t a = i > 0 ? i - 1 : 0;
  const uint32_t b = i > 0 ? i : std::min(1u, rows - 1);
  const float* t = v.a.time + first;
  if (t[b] - t[a] <= 1e-6f && a > 0) --a;
  const float dt = t[b] - t[a];
  if (!(dt > 1e-6f)) return 0.0f;
  const glm::vec3 d = v.joint(first + b, ankle) - v.joint(first + a, ankle);
  return glm::length(glm::vec2(d.x, d.z)) / dt;
}

void plant_interval(const RequestView& v, uint32_t first, uint32_t begin, uint32_t end, uint32_t foot, glm::vec2 sum) {
  const glm::vec2 pin = sum / static_cast<float>(end - begin);
  for (uint32_t i = begin; i < end; ++i) {
    float* o = v.plan(first + i, foot);
    o[0] = pin.x;
    o[1] = pin.y;
    o[2] = 1.0f;
    o[3] = static_cast<float>(begin + 1);
  }
}

uint32_t plan_foot(const RequestView& v, uint32_t first, uint32_t rows, uint32_t foot, uint32_t ankle) {
  const RefineSettings& s = v.p.settings;
  for (uint32_t i = 0; i < rows; ++i) std::fill_n(v.plan(first + i, foot), 4, 0.0f);
  uint32_t intervals = 0, begin = 0;
  bool planted = false;
  glm::vec2 sum(0.0f);
  for (uint32_t i = 0; i < rows; ++i) {
    const float prob = v.foot_contact(first + i, foot);
    const float height = v.lowest_foot_marker(first + i, foot);
    const float speed = ankle_speed(v, first, rows, i, ankle);
    if (!planted && prob >= s.contact_on && height < s.plant_height_on && speed < s.plant_speed_on) {
      planted = true;
      begin = i;
      sum = glm::vec2(0.0f);
    } else if (planted && (prob < s.contact_off || height > s.plant_height_off || speed > s.plant_speed_off)) {
      plant_interval(v, first, begin, i, foot, sum);
      planted = false;
      ++intervals;
    }
    if (planted) {
      const glm::vec3 c = v.joint(first + i, ankle);
      sum += glm::vec2(c.x, c.z);
    }
  }
  if (planted) {
    plant_interval(v, first, begin, rows, foot, sum);
    ++intervals;
  }
  if (s.blend_seconds <= 0.0f) return intervals;
  for (int dir = 0; dir < 2; ++dir) {
    bool seen = false;
    float edge = 0.0f, held = 0.0f;
    glm::vec2 pin(0.0f);
    for (uint32_t k = 0; k < rows; ++k) {
      const uint32_t i = dir == 0 ? k : rows - 1 - k;
      float* o = v.plan(first + i, foot);
      const float t = v.a.time[first + i];
      if (o[2] == 1.0f) {
        seen = true;
        edge = t;
        pin = {o[0], o[1]};
        held = o[3];
        continue;
      }
      if (!seen) continue;
      const float x = 1.0f - std::abs(t - edge) / s.blend_seconds;
      if (x <= 0.0f) continue;
      const float w = smoothstep(x);
      if (w > o[2]) {
        o[0] = pin.x;
        o[1] = pin.y;
        o[2] = w;
        o[3] = held;
      }
    }
  }
  return intervals;
}

glm::vec4 plan_at(const RequestView& v, uint32_t grid, uint32_t grid_total, float t, uint32_t foot) {
  uint32_t lo = 0, hi = grid_total - 1;
  while (hi - lo > 1) {
    const uint32_t mid = (lo + hi) / 2;
    if (v.a.time[grid + mid] <= t)
      lo = mid;
    else
      hi = mid;
  }
  const float t0 = v.a.time[grid + lo], t1 = v.a.time[grid + hi];
  const float f = t1 > t0 ? std::clamp((t - t0) / (t1 - t0), 0.0f, 1.0f) : 0.0f;
  const float* o0 = v.plan(grid + lo, foot);
  const float* o1 = v.plan(grid + hi, foot);
  const float* src = o0[2] >= o1[2] ? o0 : o1;
  return {src[0], src[1], glm::mix(o0[2], o1[2], f), src[3]};
}

void refine_request(const RequestView& v, const RefinePiece& piece) {
  const RefinePoseParams& p = v.p;
  const RefineRig& rig = p.rig;
  const RefineSettings& st = p.settings;
  const uint32_t first = piece.first_row, rows = piece.approach_rows + piece.manipulation_rows;
  const uint32_t grid = piece.grid_first, grid_total = 2 * piece.grid_rows;
  const bool feet = st.feet, hand = st.hand && piece.manipulation_rows > 0;

  uint32_t intervals[2] = {0, 0};
  if (feet) {
    for (uint32_t foot = 0; foot < 2; ++foot) intervals[foot] = plan_foot(v, grid, grid_total, foot, rig.ankle[foot]);
  }

  const uint32_t touch = grid + grid_total / 2, last = grid + grid_total - 1;
  glm::vec3 gap(0.0f), spread_t(0.0f);
  glm::mat3 spread_r(1.0f);
  float residual_degrees = 0.0f, residual_metres = 0.0f;
  if (hand) {
    const float* to = v.a.touch_objects + uint64_t{piece.sequence} * 12;
    const glm::mat3 r_obj = from_rows(to);
    const glm::vec3 t_obj(to[9], to[10], to[11]);
    const glm::vec3 palm_touch = v.marker(touch, rig.palm_marker);
    if (p.object_points > 0) {
      float best = 1e30f;
      glm::vec3 nearest = palm_touch;
      for (uint32_t k = 0; k < p.object_points; ++k) {
        const float* o = v.a.object_points + (uint64_t{piece.sequence} * p.object_points + k) * 3;
        const glm::vec3 q = r_obj * glm::vec3(o[0], o[1], o[2]) + t_obj;
        const float d2 = glm::dot(q - palm_touch, q - palm_touch);
        if (d2 < best) {
          best = d2;
          nearest = q;
        }
      }
      gap = nearest - palm_touch;
      const float len = glm::length(gap);
      if (len > st.max_reach) gap *= st.max_reach / len;
    }
    const float* so = v.a.sampler_out + uint64_t{piece.sequence} * p.sampler_row_stride;
    const glm::mat3 r_off = from_rows(rotation_from_6d(so + 3).data());
    const glm::mat3 r_target = r_off * r_obj;
    const glm::vec3 t_target = t_obj + glm::vec3(so[0], so[1], so[2]);
    const glm::vec3 p_1 = v.joint(touch, rig.wrist) + gap, p_n = v.joint(last, rig.wrist) + gap;
    const glm::mat3 carry = v.world_rotation(last, rig.wrist) * glm::transpose(v.world_rotation(touch, rig.wrist));
    const glm::mat3 r_final = carry * r_obj;
    const glm::vec3 t_final = carry * (t_obj - p_1) + p_n;
    spread_r = r_target * glm::transpose(r_final);
    spread_t = t_target - spread_r * (t_final - p_n) - p_n;
    residual_degrees = rotation_angle_degrees(spread_r);
    residual_metres = glm::length(t_target - t_final);
  }
  float* summary = v.a.summary + uint64_t{piece.sequence} * kRefineSummary;
  const float figures[kRefineSummary] = {gap.x,
                                         gap.y,
                                         gap.z,
                                         glm::length(gap),
                                         residual_degrees,
                                         residual_metres,
                                         static_cast<float>(intervals[0]),
                                         static_cast<float>(intervals[1])};
  std::copy(figures, figures + kRefineSummary, summary);
  if (!feet && !hand) return;

  const float t_touch = v.a.time[touch], t_end = v.a.time[last];
  for (uint32_t i = 0; i < rows; ++i) {
    const uint32_t row = first + i;
    const float t = v.a.time[row];
    const glm::mat3 root = v.world_rotation(row, 0);
    float r = 0.0f, s = 0.0f;
    if (hand) {
      if (i >= piece.approach_rows) {
        r = 1.0f;
        s = t_end > t_touch ? smoothstep((t - t_touch) / (t_end - t_touch)) : 0.0f;
      } else if (st.reach_seconds > 0.0f) {
        r = smoothstep((t - (t_touch - st.reach_seconds)) / st.reach_seconds);
      } else {
        r = t >= t_touch ? 1.0f : 0.0f;
      }
    }
    const bool arm_moves = hand && (r > 0.0f || s > 0.0f);
    glm::vec3 wrist_target(0.0f), lean(0.0f);
    if (arm_moves) {
      wrist_target = v.joint(row, rig.wrist) + r * gap + s * spread_t;
      const glm::vec3 reach = wrist_target - v.joint(row, rig.shoulder);
      const float arm = glm::length(v.joint(row, rig.elbow) - v.joint(row, rig.shoulder)) +
                        glm::length(v.joint(row, rig.wrist) - v.joint(row, rig.elbow));
      const float excess = glm::length(reach) - 0.98f * arm;
      const glm::vec2 across(reach.x, reach.z);
      if (feet && excess > 0.0f && glm::length(across) > 1e-4f) {
        const glm::vec2 towards = glm::normalize(across) * std::min(excess, st.max_lean);
        lean = glm::vec3(towards.x, 0.0f, towards.y);
      }
    }
    glm::vec3 ankle_target[2];
    glm::mat3 ankle_world[2];
    float drop = 0.0f;
    bool legs_move = lean != glm::vec3(0.0f);
    for (uint32_t foot = 0; foot < 2 && feet; ++foot) {
      const glm::vec3 c = v.joint(row, rig.ankle[foot]);
      const float lowest = v.lowest_foot_marker(row, foot);
      const glm::vec4 at = plan_at(v, grid, grid_total, t, foot);
      float* o = v.plan(row, foot);
      o[0] = at.x;
      o[1] = at.y;
      o[2] = at.z;
      o[3] = at.w;
      const float w = at.z;
      ankle_world[foot] = v.world_rotation(row, rig.ankle[foot]);
      float planted_y = c.y - lowest;
      if (w > 0.0f) {
        const uint32_t held = grid + static_cast<uint32_t>(at.w) - 1;
        const glm::mat3 r_held = v.world_rotation(held, rig.ankle[foot]);
        ankle_world[foot] = partial_rotation(r_held * glm::transpose(ankle_world[foot]), w) * ankle_world[foot];
        planted_y = v.joint(held, rig.ankle[foot]).y - v.lowest_foot_marker(held, foot);
      }
      glm::vec3 target = glm::mix(c, glm::vec3(at.x, planted_y, at.y), w);
      target.y = std::max(target.y, c.y - lowest);
      ankle_target[foot] = target;
      if (w > 0.0f || lowest < 0.0f) legs_move = true;
      const glm::vec3 a = v.joint(row, rig.hip[foot]) + lean;
      const glm::vec3 knee = v.joint(row, rig.knee[foot]);
      const float reach = glm::length(knee - v.joint(row, rig.hip[foot])) + glm::length(c - knee) - 2e-3f;
      const glm::vec3 d = target - a;
      const float across = d.x * d.x + d.z * d.z;
      if (glm::dot(d, d) > reach * reach) {
        if (across < reach * reach) drop = std::max(drop, -d.y - std::sqrt(reach * reach - across));
      }
    }
    drop = std::clamp(drop, 0.0f, 0.3f);
    if (!legs_move && drop == 0.0f && !arm_moves) continue;
    const glm::vec3 shift = lean - glm::vec3(0.0f, drop, 0.0f);
    float* translation = v.a.translations + uint64_t{row} * 3;
    translation[0] += shift.x;
    translation[1] += shift.y;
    translation[2] += shift.z;
    for (uint32_t foot = 0; foot < 2 && feet && (legs_move || drop > 0.0f); ++foot) {
      const glm::vec3 a = v.joint(row, rig.hip[foot]) + shift, b = v.joint(row, rig.knee[foot]) + shift;
      const glm::vec3 c = v.joint(row, rig.ankle[foot]) + shift;
      glm::mat3 root_turn, mid_turn;
      two_bone_ik(a, b, c, ankle_target[foot], root * glm::vec3(0.0f, 0.0f, 1.0f), root_turn, mid_turn);
      const glm::mat3 g_hip = root_turn * v.world_rotation(row, rig.hip[foot]);
      const glm::mat3 g_knee = mid_turn * root_turn * v.world_rotation(row, rig.knee[foot]);
      v.store_local(row, rig.hip[foot], glm::transpose(root) * g_hip);
      v.store_local(row, rig.knee[foot], glm::transpose(g_hip) * g_knee);
      v.store_local(row, rig.ankle[foot], glm::transpose(g_knee) * ankle_world[foot]);
    }
    if (arm_moves) {
      const glm::vec3 a = v.joint(row, rig.shoulder) + shift, b = v.joint(row, rig.elbow) + shift;
      const glm::vec3 c = v.joint(row, rig.wrist) + shift;
      const glm::mat3 wrist_world = partial_rotation(spread_r, s) * v.world_rotation(row, rig.wrist);
      glm::mat3 root_turn, mid_turn;
      two_bone_ik(a, b, c, wrist_target, root * glm::vec3(0.0f, 0.0f, -1.0f), root_turn, mid_turn);
      const glm::mat3 parent = v.world_rotation(row, rig.arm_parent);
      const glm::mat3 g_shoulder = root_turn * v.world_rotation(row, rig.shoulder);
      const glm::mat3 g_elbow = mid_turn * root_turn * v.world_rotation(row, rig.elbow);
      v.store_local(row, rig.shoulder, glm::transpose(parent) * g_shoulder);
      v.store_local(row, rig.elbow, glm::transpose(g_shoulder) * g_elbow);
      v.store_local(row, rig.wrist, glm::transpose(g_elbow) * wrist_world);
    }
  }
}

}  // namespace

void cpu_refine_pose(const RefinePoseParams& p, const RefinePoseArrays& a, int threads) {
  const RequestView view{p, a};
#pragma omp parallel for num_threads(threads) schedule(dynamic)
  for (int64_t k = 0; k < static_cast<int64_t>(p.pieces.size()); ++k) {
    refine_request(view, p.pieces[static_cast<size_t>(k)]);
  }
}

void cpu_attach_object(const AttachObjectParams& p, const float* joints, const float* transforms,
                       const float* touch_objects, float* rotations, float* translations, int threads) {
  struct Row {
    uint32_t sequence, touch, row;
  };
  std::vector<Row> rows;
  for (const FramePiece& piece : p.pieces) {
    for (uint32_t i = 0; i < piece.rows; ++i) rows.push_back({piece.sequence, piece.first_row, piece.first_row + i});
  }
  auto joint = [&](uint32_t row) { return joint_position(joints, row, p.wrist); };
  auto world_rotation = [&](uint32_t row) { return joint_world_rotation(transforms, row, p.wrist); };
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int64_t n = 0; n < static_cast<int64_t>(rows.size()); ++n) {
    const Row& r = rows[static_cast<size_t>(n)];
    const float* to = touch_objects + uint64_t{r.sequence} * 12;
    const glm::mat3 carry = world_rotation(r.row) * glm::transpose(world_rotation(r.touch));
    Matrix3 carried;
    to_rows(carry * from_rows(to), carried.data());
    const Matrix3 projected = rotation_from_quaternion(quaternion_from_rotation(carried));
    std::copy(projected.begin(), projected.end(), rotations + uint64_t{r.row} * 9);
    const glm::vec3 t = carry * (glm::vec3(to[9], to[10], to[11]) - joint(r.touch)) + joint(r.row);
    float* out = translations + uint64_t{r.row} * 3;
    out[0] = t.x;
    out[1] = t.y;
    out[2] = t.z;
  }
}

}  // namespace toho::runtime
