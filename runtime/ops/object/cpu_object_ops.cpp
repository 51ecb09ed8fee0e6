#include "runtime/ops/object/cpu_object_ops.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "runtime/math/kabsch.hpp"

namespace toho::runtime {

void cpu_bps_encode(const BpsParams& p, const float* points, const float* rotations, const float* basis, float* out,
                    int threads) {
  // Points rotated once per request into structure-of-arrays form, then each basis point's
  // minimum over kLanes independent running minima, which the compiler turns into SIMD
  // (a single running minimum is a loop-carried dependency it cannot vectorize).
  constexpr uint32_t kLanes = 16;
  const uint32_t padded = (p.points + kLanes - 1) / kLanes * kLanes;
#pragma omp parallel num_threads(threads)
  {
    std::vector<float> px(padded), py(padded), pz(padded);
    int64_t current = -1;
#pragma omp for schedule(static)
    for (int64_t n = 0; n < int64_t{p.requests} * p.basis_points; ++n) {
      const int64_t request = n / p.basis_points;
      const uint64_t k = static_cast<uint64_t>(n % p.basis_points);
      if (request != current) {
        current = request;
        const float* r = rotations + request * 9;
        const float* pts = points + static_cast<uint64_t>(request) * p.points * 3;
        for (uint32_t j = 0; j < padded; ++j) {
          const float* q = pts + 3 * std::min(j, p.points - 1);  // padding repeats the last point
          px[j] = r[0] * q[0] + r[1] * q[1] + r[2] * q[2];
          py[j] = r[3] * q[0] + r[4] * q[1] + r[5] * q[2];
          pz[j] = r[6] * q[0] + r[7] * q[1] + r[8] * q[2];
        }
      }
      const float bx = basis[3 * k], by = basis[3 * k + 1], bz = basis[3 * k + 2];
      float best[kLanes];
      std::fill(best, best + kLanes, std::numeric_limits<float>::max());
      for (uint32_t j = 0; j < padded; j += kLanes) {
        for (uint32_t l = 0; l < kLanes; ++l) {
          const float dx = px[j + l] - bx, dy = py[j + l] - by, dz = pz[j + l] - bz;
          const float d2 = dx * dx + dy * dy + dz * dz;
          best[l] = d2 < best[l] ? d2 : best[l];
        }
      }
      out[static_cast<uint64_t>(request) * p.out_row_stride + p.out_column + k] =
          std::sqrt(*std::min_element(best, best + kLanes));
    }
  }
}

void cpu_object_motion(const ObjectMotionParams& p, const float* markers, const float* touch_objects, float* rotations,
                       float* translations, int threads) {
  struct Row {
    uint32_t sequence, touch, row;
  };
  std::vector<Row> rows;
  for (const FramePiece& piece : p.pieces) {
    for (uint32_t i = 0; i < piece.rows; ++i) rows.push_back({piece.sequence, piece.first_row, piece.first_row + i});
  }
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int64_t n = 0; n < static_cast<int64_t>(rows.size()); ++n) {
    const Row& r = rows[static_cast<size_t>(n)];
    const float* m1 = markers + uint64_t{r.touch} * p.marker_stride * 3;
    const float* mn = markers + uint64_t{r.row} * p.marker_stride * 3;
    float c1[3] = {m1[0], m1[1], m1[2]}, cn[3] = {mn[0], mn[1], mn[2]};
    Matrix3 s{};
    for (int i = 1; i < 6; ++i) {
      float a[3], b[3];
      for (int c = 0; c < 3; ++c) {
        c1[c] += m1[3 * i + c];
        cn[c] += mn[3 * i + c];
        a[c] = m1[3 * i + c] - m1[c];
        b[c] = mn[3 * i + c] - mn[c];
      }
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) s[3 * row + col] += b[row] * a[col];
    }
    for (int c = 0; c < 3; ++c) c1[c] /= 6.0f, cn[c] /= 6.0f;
    const Matrix3 rot = best_rotation(s);
    const float* rot_1 = touch_objects + uint64_t{r.sequence} * 12;
    const float* t_1 = rot_1 + 9;
    float* out_r = rotations + uint64_t{r.row} * 9;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        out_r[3 * i + j] = rot[i] * rot_1[j] + rot[3 + i] * rot_1[3 + j] + rot[6 + i] * rot_1[6 + j];
    const float d[3] = {t_1[0] - c1[0], t_1[1] - c1[1], t_1[2] - c1[2]};
    float* out_t = translations + uint64_t{r.row} * 3;
    for (int i = 0; i < 3; ++i) out_t[i] = cn[i] + d[0] * rot[i] + d[1] * rot[3 + i] + d[2] * rot[6 + i];
  }
}

}  // namespace toho::runtime
