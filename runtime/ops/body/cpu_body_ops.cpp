#include "runtime/ops/body/cpu_body_ops.hpp"

#include <algorithm>
#include <vector>

#include "runtime/math/motion_math.hpp"

namespace toho::runtime {
namespace {

struct Row {
  uint32_t sequence;
  uint32_t row;
};

// Every row the pieces cover, so that OpenMP can split frames evenly whatever the pieces are.
std::vector<Row> rows_of(std::span<const FramePiece> pieces) {
  std::vector<Row> rows;
  for (const FramePiece& piece : pieces) {
    for (uint32_t i = 0; i < piece.rows; ++i) rows.push_back({piece.sequence, piece.first_row + i});
  }
  return rows;
}

float dot3(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

void cpu_rot6d_to_matrix(const Rot6dParams& p, const float* rot6d, float* matrices, int threads) {
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int64_t i = 0; i < static_cast<int64_t>(p.count); ++i) {
    const Matrix3 r = rotation_from_6d(rot6d + 6 * i);
    std::copy(r.begin(), r.end(), matrices + 9 * i);
  }
}

void cpu_forward_kinematics(const ForwardKinematicsParams& p, const float* rotations, const float* translations,
                            const float* rest_joints, float* joints, float* transforms, float* pose_features,
                            int threads) {
  const std::vector<Row> rows = rows_of(p.pieces);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int64_t n = 0; n < static_cast<int64_t>(rows.size()); ++n) {
    const uint64_t row = rows[static_cast<size_t>(n)].row;
    const float* rest = rest_joints + uint64_t{rows[static_cast<size_t>(n)].sequence} * kBodyJoints * 3;
    const float* t = translations + row * 3;
    float* g_row = transforms + row * kBodyJoints * 12;
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      const float* l = rotations + (row * kBodyJoints + j) * 9;
      float* g = g_row + 12 * j;
      const int32_t parent = p.parents[j];
      if (parent < 0) {
        for (int i = 0; i < 3; ++i) {
          for (int k = 0; k < 3; ++k) g[4 * i + k] = l[3 * i + k];
          g[4 * i + 3] = rest[3 * j + i];
        }
      } else {
        const float* pg = g_row + 12 * parent;
        const float rel[3] = {rest[3 * j] - rest[3 * parent], rest[3 * j + 1] - rest[3 * parent + 1],
                              rest[3 * j + 2] - rest[3 * parent + 2]};
        for (int i = 0; i < 3; ++i) {
          const float* pr = pg + 4 * i;
          for (int k = 0; k < 3; ++k) g[4 * i + k] = pr[0] * l[k] + pr[1] * l[3 + k] + pr[2] * l[6 + k];
          g[4 * i + 3] = dot3(pr, rel) + pr[3];
        }
      }
      for (int i = 0; i < 3; ++i) joints[(row * kBodyJoints + j) * 3 + i] = g[4 * i + 3] + t[i];
      if (p.pose_features && j > 0) {
        float* f = pose_features + row * kPoseFeatures + (j - 1) * 9;
        for (int k = 0; k < 9; ++k) f[k] = l[k] - (k % 4 == 0 ? 1.0f : 0.0f);
      }
    }
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      float* g = g_row + 12 * j;
      for (int i = 0; i < 3; ++i) g[4 * i + 3] = g[4 * i + 3] - dot3(g + 4 * i, rest + 3 * j) + t[i];
    }
  }
}

void cpu_skin(const SkinParams& p, const float* shaped, const uint32_t* influence_joints,
              const float* influence_weights, const float* pose_offsets, const float* transforms, float* posed,
              int threads) {
  const std::vector<Row> rows = rows_of(p.pieces);
  const int64_t work = static_cast<int64_t>(rows.size()) * p.vertices;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int64_t n = 0; n < work; ++n) {
    const Row& r = rows[static_cast<size_t>(n / p.vertices)];
    const uint64_t v = static_cast<uint64_t>(n % p.vertices);
    const uint64_t row = r.row;
    const float* s = shaped + (uint64_t{r.sequence} * p.vertices + v) * 3;
    float rest[4] = {s[0], s[1], s[2], 1.0f};
    if (p.pose_offsets) {
      const float* o = pose_offsets + (row * p.vertices + v) * 3;
      for (int c = 0; c < 3; ++c) rest[c] += o[c];
    }
    float m[12] = {};
    for (uint32_t i = 0; i < p.influences; ++i) {
      const float w = influence_weights[v * p.influences + i];
      const uint32_t joint = std::min(influence_joints[v * p.influences + i], kBodyJoints - 1);
      const float* a = transforms + (row * kBodyJoints + joint) * 12;
      for (int k = 0; k < 12; ++k) m[k] += w * a[k];
    }
    float* out = posed + (row * p.vertices + v) * 3;
    for (int c = 0; c < 3; ++c) {
      const float* mr = m + 4 * c;
      out[c] = mr[0] * rest[0] + mr[1] * rest[1] + mr[2] * rest[2] + mr[3] * rest[3];
    }
  }
}

}  // namespace toho::runtime
