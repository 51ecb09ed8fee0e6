#include "runtime/ops/request/cpu_request_ops.hpp"

#include <cmath>

#include "runtime/math/motion_math.hpp"

namespace toho::runtime {

void cpu_object_placement(const ObjectPlacementParams& p, const float* sampler_out, const float* initial,
                          float* goal_input, float* bps_rotations) {
  for (uint32_t r = 0; r < p.requests; ++r) {
    const float* so = sampler_out + uint64_t{r} * p.sampler_row_stride;
    const float* init = initial + uint64_t{r} * 12;
    const Matrix3 off = rotation_from_6d(so + 3);
    const uint64_t task = uint64_t{p.requests} + r;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        bps_rotations[task * 9 + 3 * i + j] =
            off[3 * i] * init[j] + off[3 * i + 1] * init[3 + j] + off[3 * i + 2] * init[6 + j];
      }
      goal_input[task * p.goal_row_stride + p.goal_t_column + i] = init[9 + i] + so[i];
    }
  }
}

void cpu_segment_keyframes(const SegmentKeyframesParams& p, const float* goal_out, const float* start,
                           const float* rest_joints, float* x_h, float* key_rotations, float* key_translations,
                           float* frames) {
  const uint32_t n = p.requests, joints = p.joints, pose = 6 * joints;
  for (uint32_t s = 0; s < 2 * n; ++s) {
    const uint32_t r = s % n;
    const bool approach = s < n;
    // Keyframe k's 6D pose and translation (approach: start -> touch; manipulation: touch -> task).
    auto keyframe = [&](uint32_t k) -> const float* {
      if (approach && k == 0) return start + uint64_t{r} * (pose + 3);
      return goal_out + uint64_t{(approach || k == 0) ? r : n + r} * p.goal_row_stride;
    };
    const float* pelvis = rest_joints + uint64_t{r} * joints * 3;
    const Matrix3 start_root = rotation_from_6d(keyframe(0));
    const float* start_t = keyframe(0) + pose;
    const float fx = start_root[2], fz = start_root[8];
    const float len = std::sqrt(fx * fx + fz * fz);
    const float c = len > 1e-6f ? fz / len : 1.0f, sn = len > 1e-6f ? fx / len : 0.0f;
    const float ox = pelvis[0] + start_t[0], oz = pelvis[2] + start_t[2];
    float* fr = frames + 4ull * s;
    fr[0] = c, fr[1] = sn, fr[2] = ox, fr[3] = oz;
    float* xo = x_h + uint64_t{s} * (2 * pose + 3);
    float t_key[2][3];
    for (uint32_t k = 0; k < 2; ++k) {
      const float* key = keyframe(k);
      for (uint32_t j = 0; j < joints; ++j) {
        Matrix3 rot = rotation_from_6d(key + 6 * j);
        if (j == 0) {
          const Matrix3 raw = rot;
          for (int col = 0; col < 3; ++col) {
            rot[col] = c * raw[col] - sn * raw[6 + col];
            rot[6 + col] = sn * raw[col] + c * raw[6 + col];
          }
        }
        float* kr = key_rotations + ((uint64_t{s} * 2 + k) * joints + j) * 9;
        for (int i = 0; i < 9; ++i) kr[i] = rot[i];
        for (int i = 0; i < 6; ++i) xo[k * pose + 6 * j + i] = rot[i];
      }
      const float* t = key + pose;
      const float q[3] = {pelvis[0] + t[0] - ox, pelvis[1] + t[1], pelvis[2] + t[2] - oz};
      t_key[k][0] = c * q[0] - sn * q[2] - pelvis[0];
      t_key[k][1] = q[1] - pelvis[1];
      t_key[k][2] = sn * q[0] + c * q[2] - pelvis[2];
      for (int i = 0; i < 3; ++i) key_translations[6ull * s + 3 * k + i] = t_key[k][i];
    }
    for (int i = 0; i < 3; ++i) xo[2 * pose + i] = t_key[1][i] - t_key[0][i];
  }
}

void cpu_segment_to_canonical(const SegmentToCanonicalParams& p, const float* frames, const float* rest_joints,
                              float* rotations, float* translations, int threads) {
#pragma omp parallel for num_threads(threads) schedule(dynamic)
  for (int64_t i = 0; i < static_cast<int64_t>(p.pieces.size()); ++i) {
    const FramePiece& piece = p.pieces[static_cast<size_t>(i)];
    const float* fr = frames + 4ull * piece.sequence;
    const float c = fr[0], sn = fr[1];
    const float* pelvis = rest_joints + uint64_t{piece.sequence % p.requests} * p.joints * 3;
    for (uint32_t local = 0; local < piece.rows; ++local) {
      const uint64_t row = uint64_t{piece.first_row} + local;
      float* rot = rotations + row * p.joints * 9;
      for (int col = 0; col < 3; ++col) {
        const float r0 = rot[col], r2 = rot[6 + col];
        rot[col] = c * r0 + sn * r2;
        rot[6 + col] = -sn * r0 + c * r2;
      }
      float* t = translations + row * 3;
      const float q[3] = {t[0] + pelvis[0], t[1] + pelvis[1], t[2] + pelvis[2]};
      t[0] = c * q[0] + sn * q[2] + fr[2] - pelvis[0];
      t[1] = q[1] - pelvis[1];
      t[2] = -sn * q[0] + c * q[2] + fr[3] - pelvis[2];
    }
  }
}

}  // namespace toho::runtime
