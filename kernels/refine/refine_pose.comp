#version 450
// Stage 5 (include/toho/refine_ops.hpp, RefinePoseParams): one invocation per request, which
// walks its frames in order; mirrored by cpu_refine_pose in runtime/ops/refine/cpu_refine_ops.cpp.
#extension GL_GOOGLE_include_directive : require

#include "refine_math.glsl"

layout(local_size_x = 64) in;

const uint J = 55u;  // kBodyJoints

layout(std430, binding = 0) readonly buffer Joints { float joints[]; };               // [rows][J][3]
layout(std430, binding = 1) readonly buffer Transforms { float transforms[]; };       // [rows][J][12]
layout(std430, binding = 2) readonly buffer Markers { float markers[]; };             // [rows][stride][3]
layout(std430, binding = 3) readonly buffer Contacts { float contacts[]; };           // [rows][8] logits
layout(std430, binding = 4) readonly buffer Times { float times[]; };                 // [rows]
layout(std430, binding = 5) readonly buffer TouchObjects { float touch_objects[]; };  // [S][12]
layout(std430, binding = 6) readonly buffer SamplerOut { float sampler_out[]; };      // [S][stride]
layout(std430, binding = 7) readonly buffer ObjectPoints { float object_points[]; };  // [S][points][3]
layout(std430, binding = 8) readonly buffer PieceBuffer { uint pieces[]; };           // RefinePiece (6 words)
layout(std430, binding = 9) buffer Rotations { float rotations[]; };                  // [rows][J][9]
layout(std430, binding = 10) buffer Translations { float translations[]; };           // [rows][3]
layout(std430, binding = 11) buffer Plan { float plan[]; };                           // [rows][8]
layout(std430, binding = 12) writeonly buffer Summary { float summary[]; };           // [S][8]

// Mirrored by RefinePosePushConstants in runtime/ops/refine/refine_plan.hpp.
layout(push_constant) uniform RefinePosePush {
  uint pieces_count;
  uint marker_stride;
  uint object_points_count;
  uint sampler_row_stride;
  uint flags;        // bit 0 feet, bit 1 hand
  uint legs;         // bytes: left hip, knee, ankle, right hip
  uint legs_arm;     // bytes: right knee, right ankle, arm parent, shoulder
  uint arm_markers;  // bytes: elbow, wrist, palm marker, first foot marker
  float contact_on;
  float contact_off;
  float plant_height_on;
  float plant_height_off;
  float plant_speed_on;
  float plant_speed_off;
  float blend_seconds;
  float reach_seconds;
  float max_reach;
  float max_lean;
} pc;

uint byte_of(uint word, uint i) { return (word >> (8u * i)) & 0xffu; }

vec3 joint(uint row, uint j) {
  const uint o = (row * J + j) * 3u;
  return vec3(joints[o], joints[o + 1u], joints[o + 2u]);
}
mat3 world_rotation(uint row, uint j) {
  const uint o = (row * J + j) * 12u;
  return mat3(vec3(transforms[o], transforms[o + 4u], transforms[o + 8u]),
              vec3(transforms[o + 1u], transforms[o + 5u], transforms[o + 9u]),
              vec3(transforms[o + 2u], transforms[o + 6u], transforms[o + 10u]));
}
vec3 marker(uint row, uint i) {
  const uint o = (row * pc.marker_stride + i) * 3u;
  return vec3(markers[o], markers[o + 1u], markers[o + 2u]);
}
void store_local(uint row, uint j, mat3 m) {
  const uint o = (row * J + j) * 9u;
  for (uint i = 0u; i < 3u; ++i) {
    rotations[o + 3u * i] = m[0][i];
    rotations[o + 3u * i + 1u] = m[1][i];
    rotations[o + 3u * i + 2u] = m[2][i];
  }
}

float sigmoid(float x) { return 1.0 / (1.0 + exp(-x)); }

// The foot's contact probability: the largest of its four markers' (left, right alternate).
float foot_contact(uint row, uint foot) {
  float p = 0.0;
  for (uint k = 0u; k < 4u; ++k) p = max(p, sigmoid(contacts[row * 8u + 2u * k + foot]));
  return p;
}

float lowest_foot_marker(uint row, uint foot, uint first_foot_marker) {
  float y = 1e30;
  for (uint k = 0u; k < 4u; ++k) y = min(y, marker(row, first_foot_marker + 2u * k + foot).y);
  return y;
}

// The ankle's horizontal speed at frame i (a backward difference; forward at the first frame;
// a frame at the same time as the one before, the touch frame twice, looks one further back).
float ankle_speed(uint first, uint rows, uint i, uint ankle) {
  uint a = i > 0u ? i - 1u : 0u;
  const uint b = i > 0u ? i : min(1u, rows - 1u);
  if (times[first + b] - times[first + a] <= 1e-6 && a > 0u) --a;
  const float dt = times[first + b] - times[first + a];
  return dt > 1e-6 ? length(joint(first + b, ankle).xz - joint(first + a, ankle).xz) / dt : 0.0;
}

// An interval's rows get its pin (the mean ankle position), weight 1 and the row the foot's
// rotation is held at (its first, + 1).
void plant_interval(uint first, uint begin, uint end, uint foot, vec2 sum) {
  const vec2 pin = sum / float(end - begin);
  for (uint i = begin; i < end; ++i) {
    const uint o = (first + i) * 8u + 4u * foot;
    plan[o] = pin.x;
    plan[o + 1u] = pin.y;
    plan[o + 2u] = 1.0;
    plan[o + 3u] = float(begin + 1u);
  }
}

// Fills the plan rows of one foot: pins and weights; returns the planted intervals.
uint plan_foot(uint first, uint rows, uint foot, uint ankle, uint foot_first) {
  for (uint i = 0u; i < rows; ++i) {
    const uint o = (first + i) * 8u + 4u * foot;
    plan[o] = 0.0;
    plan[o + 1u] = 0.0;
    plan[o + 2u] = 0.0;
    plan[o + 3u] = 0.0;
  }
  uint intervals = 0u, begin = 0u;
  bool planted = false;
  vec2 sum = vec2(0.0);
  for (uint i = 0u; i < rows; ++i) {
    const float p = foot_contact(first + i, foot);
    const float height = lowest_foot_marker(first + i, foot, foot_first);
    const float speed = ankle_speed(first, rows, i, ankle);
    if (!planted && p >= pc.contact_on && height < pc.plant_height_on && speed < pc.plant_speed_on) {
      planted = true;
      begin = i;
      sum = vec2(0.0);
    } else if (planted && (p < pc.contact_off || height > pc.plant_height_off || speed > pc.plant_speed_off)) {
      plant_interval(first, begin, i, foot, sum);
      planted = false;
      ++intervals;
    }
    if (planted) sum += joint(first + i, ankle).xz;
  }
  if (planted) {
    plant_interval(first, begin, rows, foot, sum);
    ++intervals;
  }
  if (pc.blend_seconds <= 0.0) return intervals;
  // The pins blend in and out: forward from each interval's end, then back from each start.
  for (int dir = 0; dir < 2; ++dir) {
    bool seen = false;
    float edge = 0.0, held = 0.0;
    vec2 pin = vec2(0.0);
    for (uint k = 0u; k < rows; ++k) {
      const uint i = dir == 0 ? k : rows - 1u - k;
      const uint o = (first + i) * 8u + 4u * foot;
      const float t = times[first + i];
      if (plan[o + 2u] == 1.0) {
        seen = true;
        edge = t;
        pin = vec2(plan[o], plan[o + 1u]);
        held = plan[o + 3u];
        continue;
      }
      if (!seen) continue;
      const float x = 1.0 - abs(t - edge) / pc.blend_seconds;
      if (x <= 0.0) continue;
      const float w = smoothstep(0.0, 1.0, x);
      if (w > plan[o + 2u]) {
        plan[o] = pin.x;
        plan[o + 1u] = pin.y;
        plan[o + 2u] = w;
        plan[o + 3u] = held;
      }
    }
  }
  return intervals;
}

mat3 load_rows(float r0, float r1, float r2, float r3, float r4, float r5, float r6, float r7, float r8) {
  return mat3(vec3(r0, r3, r6), vec3(r1, r4, r7), vec3(r2, r5, r8));
}

// The plan of one foot at time t, interpolated between the grid rows around it: pin x, z,
// weight and held row + 1 (the pin and held row of the heavier neighbour).
vec4 plan_at(uint grid, uint grid_total, float t, uint foot) {
  uint lo = 0u, hi = grid_total - 1u;
  while (hi - lo > 1u) {
    const uint mid = (lo + hi) / 2u;
    if (times[grid + mid] <= t) lo = mid; else hi = mid;
  }
  const float t0 = times[grid + lo], t1 = times[grid + hi];
  const float f = t1 > t0 ? clamp((t - t0) / (t1 - t0), 0.0, 1.0) : 0.0;
  const uint o0 = (grid + lo) * 8u + 4u * foot, o1 = (grid + hi) * 8u + 4u * foot;
  const uint src = plan[o0 + 2u] >= plan[o1 + 2u] ? o0 : o1;
  return vec4(plan[src], plan[src + 1u], mix(plan[o0 + 2u], plan[o1 + 2u], f), plan[src + 3u]);
}

void main() {
  const uint piece = gl_GlobalInvocationID.x;
  if (piece >= pc.pieces_count) return;
  const uint sequence = pieces[6u * piece], first = pieces[6u * piece + 1u];
  const uint approach_rows = pieces[6u * piece + 2u], manipulation_rows = pieces[6u * piece + 3u];
  const uint grid = pieces[6u * piece + 4u], grid_total = 2u * pieces[6u * piece + 5u];
  const uint rows = approach_rows + manipulation_rows;
  const bool feet = (pc.flags & 1u) != 0u, hand = (pc.flags & 2u) != 0u && manipulation_rows > 0u;
  const uint hip[2] = uint[2](byte_of(pc.legs, 0u), byte_of(pc.legs, 3u));
  const uint knee[2] = uint[2](byte_of(pc.legs, 1u), byte_of(pc.legs_arm, 0u));
  const uint ankle[2] = uint[2](byte_of(pc.legs, 2u), byte_of(pc.legs_arm, 1u));
  const uint arm_parent = byte_of(pc.legs_arm, 2u), shoulder = byte_of(pc.legs_arm, 3u);
  const uint elbow = byte_of(pc.arm_markers, 0u), wrist = byte_of(pc.arm_markers, 1u);
  const uint palm = byte_of(pc.arm_markers, 2u), foot_first = byte_of(pc.arm_markers, 3u);

  uint intervals[2] = uint[2](0u, 0u);
  if (feet) {
    for (uint foot = 0u; foot < 2u; ++foot) intervals[foot] = plan_foot(grid, grid_total, foot, ankle[foot], foot_first);
  }

  // The hand: the gap at touch, then the residual of the carried object against stage 1's target.
  const uint touch = grid + grid_total / 2u, last = grid + grid_total - 1u;
  vec3 gap = vec3(0.0), spread_t = vec3(0.0);
  mat3 spread_r = mat3(1.0);
  float residual_degrees = 0.0, residual_metres = 0.0;
  const uint to = sequence * 12u;
  if (hand) {
    const mat3 r_obj = load_rows(touch_objects[to], touch_objects[to + 1u], touch_objects[to + 2u],
                                 touch_objects[to + 3u], touch_objects[to + 4u], touch_objects[to + 5u],
                                 touch_objects[to + 6u], touch_objects[to + 7u], touch_objects[to + 8u]);
    const vec3 t_obj = vec3(touch_objects[to + 9u], touch_objects[to + 10u], touch_objects[to + 11u]);
    const vec3 palm_touch = marker(touch, palm);
    if (pc.object_points_count > 0u) {
      float best = 1e30;
      vec3 nearest = palm_touch;
      for (uint k = 0u; k < pc.object_points_count; ++k) {
        const uint o = (sequence * pc.object_points_count + k) * 3u;
        const vec3 q = r_obj * vec3(object_points[o], object_points[o + 1u], object_points[o + 2u]) + t_obj;
        const float d2 = dot(q - palm_touch, q - palm_touch);
        if (d2 < best) {
          best = d2;
          nearest = q;
        }
      }
      gap = nearest - palm_touch;
      const float len = length(gap);
      if (len > pc.max_reach) gap *= pc.max_reach / len;
    }
    const uint so = sequence * pc.sampler_row_stride;
    const mat3 r_off = transpose(rotation_from_6d(vec3(sampler_out[so + 3u], sampler_out[so + 4u], sampler_out[so + 5u]),
                                                  vec3(sampler_out[so + 6u], sampler_out[so + 7u], sampler_out[so + 8u])));
    const mat3 r_target = r_off * r_obj;
    const vec3 t_target = t_obj + vec3(sampler_out[so], sampler_out[so + 1u], sampler_out[so + 2u]);
    const vec3 p_1 = joint(touch, wrist) + gap, p_n = joint(last, wrist) + gap;
    const mat3 carry = world_rotation(last, wrist) * transpose(world_rotation(touch, wrist));
    const mat3 r_final = carry * r_obj;
    const vec3 t_final = carry * (t_obj - p_1) + p_n;
    spread_r = r_target * transpose(r_final);
    spread_t = t_target - spread_r * (t_final - p_n) - p_n;
    residual_degrees = rotation_angle_degrees(spread_r);
    residual_metres = length(t_target - t_final);
  }
  const uint so8 = sequence * 8u;
  summary[so8] = gap.x;
  summary[so8 + 1u] = gap.y;
  summary[so8 + 2u] = gap.z;
  summary[so8 + 3u] = length(gap);
  summary[so8 + 4u] = residual_degrees;
  summary[so8 + 5u] = residual_metres;
  summary[so8 + 6u] = float(intervals[0]);
  summary[so8 + 7u] = float(intervals[1]);
  if (!feet && !hand) return;

  const float t_touch = times[touch], t_end = times[last];
  for (uint i = 0u; i < rows; ++i) {
    const uint row = first + i;
    const float t = times[row];
    const mat3 root = world_rotation(row, 0u);
    // The hand: the gap grows over the approach's last reach_seconds, the residual over the
    // manipulation; where the arm cannot reach its target, the body leans (moves) towards it.
    float r = 0.0, s = 0.0;
    if (hand) {
      if (i >= approach_rows) {
        r = 1.0;
        s = t_end > t_touch ? smoothstep(0.0, 1.0, (t - t_touch) / (t_end - t_touch)) : 0.0;
      } else if (pc.reach_seconds > 0.0) {
        r = smoothstep(0.0, 1.0, (t - (t_touch - pc.reach_seconds)) / pc.reach_seconds);
      } else {
        r = t >= t_touch ? 1.0 : 0.0;
      }
    }
    const bool arm_moves = hand && (r > 0.0 || s > 0.0);
    vec3 wrist_target = vec3(0.0), lean = vec3(0.0);
    if (arm_moves) {
      wrist_target = joint(row, wrist) + r * gap + s * spread_t;
      const vec3 reach = wrist_target - joint(row, shoulder);
      const float arm = length(joint(row, elbow) - joint(row, shoulder)) + length(joint(row, wrist) - joint(row, elbow));
      const float excess = length(reach) - 0.98 * arm;
      if (feet && excess > 0.0 && length(reach.xz) > 1e-4) {  // the legs keep the feet where they were
        const vec2 towards = normalize(reach.xz) * min(excess, pc.max_lean);
        lean = vec3(towards.x, 0.0, towards.y);
      }
    }
    // Feet: each ankle's target and how far the pelvis must come down for it.
    vec3 ankle_target[2];
    mat3 ankle_world[2];
    float drop = 0.0;
    bool legs_move = lean != vec3(0.0);
    for (uint foot = 0u; foot < 2u && feet; ++foot) {
      const vec3 c = joint(row, ankle[foot]);
      const float lowest = lowest_foot_marker(row, foot, foot_first);
      const vec4 at = plan_at(grid, grid_total, t, foot);
      const uint o = row * 8u + 4u * foot;
      plan[o] = at.x;
      plan[o + 1u] = at.y;
      plan[o + 2u] = at.z;
      plan[o + 3u] = at.w;
      const float w = at.z;
      // Planted, the foot keeps the pose it had where its interval began, on the floor.
      ankle_world[foot] = world_rotation(row, ankle[foot]);
      float planted_y = c.y - lowest;
      if (w > 0.0) {
        const uint held = grid + uint(at.w) - 1u;
        const mat3 r_held = world_rotation(held, ankle[foot]);
        ankle_world[foot] = partial_rotation(r_held * transpose(ankle_world[foot]), w) * ankle_world[foot];
        planted_y = joint(held, ankle[foot]).y - lowest_foot_marker(held, foot, foot_first);
      }
      vec3 target = mix(c, vec3(at.x, planted_y, at.y), w);
      target.y = max(target.y, c.y - lowest);
      ankle_target[foot] = target;
      if (w > 0.0 || lowest < 0.0) legs_move = true;
      const vec3 a = joint(row, hip[foot]) + lean;
      const float reach = length(joint(row, knee[foot]) - joint(row, hip[foot])) +
                          length(c - joint(row, knee[foot])) - 2e-3;
      const vec3 d = target - a;
      const float across = dot(d.xz, d.xz);
      if (dot(d, d) > reach * reach) {
        // Lowering cannot help a target out of reach sideways (a far pin): leave it short.
        if (across < reach * reach) drop = max(drop, -d.y - sqrt(reach * reach - across));
      }
    }
    drop = clamp(drop, 0.0, 0.3);
    if (!legs_move && drop == 0.0 && !arm_moves) continue;
    const vec3 shift = lean - vec3(0.0, drop, 0.0);
    translations[row * 3u] += shift.x;
    translations[row * 3u + 1u] += shift.y;
    translations[row * 3u + 2u] += shift.z;
    for (uint foot = 0u; foot < 2u && feet && (legs_move || drop > 0.0); ++foot) {
      const vec3 a = joint(row, hip[foot]) + shift, b = joint(row, knee[foot]) + shift;
      const vec3 c = joint(row, ankle[foot]) + shift;
      mat3 root_turn, mid_turn;
      two_bone_ik(a, b, c, ankle_target[foot], root * vec3(0.0, 0.0, 1.0), root_turn, mid_turn);
      const mat3 g_hip = root_turn * world_rotation(row, hip[foot]);
      const mat3 g_knee = mid_turn * root_turn * world_rotation(row, knee[foot]);
      store_local(row, hip[foot], transpose(root) * g_hip);
      store_local(row, knee[foot], transpose(g_hip) * g_knee);
      store_local(row, ankle[foot], transpose(g_knee) * ankle_world[foot]);
    }
    if (arm_moves) {
      const vec3 a = joint(row, shoulder) + shift, b = joint(row, elbow) + shift, c = joint(row, wrist) + shift;
      const mat3 wrist_world = partial_rotation(spread_r, s) * world_rotation(row, wrist);
      mat3 root_turn, mid_turn;
      two_bone_ik(a, b, c, wrist_target, root * vec3(0.0, 0.0, -1.0), root_turn, mid_turn);
      const mat3 parent = world_rotation(row, arm_parent);
      const mat3 g_shoulder = root_turn * world_rotation(row, shoulder);
      const mat3 g_elbow = mid_turn * root_turn * world_rotation(row, elbow);
      store_local(row, shoulder, transpose(parent) * g_shoulder);
      store_local(row, elbow, transpose(g_shoulder) * g_elbow);
      store_local(row, wrist, transpose(g_elbow) * wrist_world);
    }
  }
}
