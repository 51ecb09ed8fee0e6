#include "runtime/ops/inr/cpu_inr_ops.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <vector>

#include "runtime/math/activation.hpp"
#include "runtime/math/motion_math.hpp"
#include "runtime/math/row_stable_gemm.hpp"

namespace toho::runtime {
namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstView = Eigen::Map<const RowMajor, Eigen::Unaligned, Eigen::OuterStride<>>;
using View = Eigen::Map<RowMajor, Eigen::Unaligned, Eigen::OuterStride<>>;

}  // namespace

void cpu_fmm_synthesize(const FmmParams& p, const float* connector, const float* w_shared, const float* b_shared,
                        float* weight, float* bias, int threads) {
  const ConstView shared(w_shared, p.out_features, p.in_features, Eigen::OuterStride<>(p.in_features));
#pragma omp parallel num_threads(threads)
  {
    RowMajor modulation;
#pragma omp for schedule(static)
    for (int64_t s = 0; s < int64_t{p.sequences}; ++s) {
      const float* row = connector + s * p.connector_stride;
      const ConstView a(row + p.a_offset, p.out_features, p.rank, Eigen::OuterStride<>(p.rank));
      const ConstView b(row + p.b_offset, p.rank, p.in_features, Eigen::OuterStride<>(p.in_features));
      modulation.noalias() = a * b;
      // 2 * sigmoid(m) = 2 / (1 + e^-m) as one vectorized array expression: 312M of these per
      // 1024 paper-size sequences made the scalar loop the cpu backend's slowest phase. It stays
      // finite for every m (e^-m overflowing to inf gives 0) and agrees with the kernel's
      // branch form to rounding. It runs in `modulation`'s own aligned storage: on a strided
      // view of the output Eigen would peel the first elements to an alignment boundary with
      // the scalar exp, so the weights' bits would depend on where the buffer lies.
      modulation.array() = 2.0f / (1.0f + (-modulation.array()).exp());
      View w(weight + s * uint64_t{p.out_features} * p.w_row_stride, p.out_features, p.w_row_stride,
             Eigen::OuterStride<>(p.w_row_stride));
      w.leftCols(p.in_features).array() = shared.array() * modulation.array();
      w.rightCols(p.w_row_stride - p.in_features).setZero();
      for (uint32_t o = 0; o < p.out_features; ++o) bias[s * p.out_features + o] = b_shared[o] + row[p.db_offset + o];
    }
  }
}

void cpu_inr_layer(const InrLayerParams& p, const float* x, const float* tau, const float* weight, const float* bias,
                   float* y, int threads) {
  const uint32_t g = 1 + 2 * p.time_frequencies;
  // Tiles of at most kTileRows frames spread over the threads, each product single-threaded on
  // whole register blocks (row_stable_gemm_nt): a τ gives the same bits however many frames
  // come with it (toho upsample relies on it).
  constexpr uint32_t kTileRows = 64;
  static_assert(kTileRows % kRowQuantum == 0);
  struct Tile {
    size_t piece;
    uint32_t first, rows;
  };
  std::vector<Tile> tiles;
  for (size_t i = 0; i < p.pieces.size(); ++i) {
    for (uint32_t first = 0; first < p.pieces[i].rows; first += kTileRows) {
      tiles.push_back({i, first, std::min(kTileRows, p.pieces[i].rows - first)});
    }
  }
#pragma omp parallel num_threads(threads)
  {
    RowMajor gamma;
    RowStableScratch scratch;
#pragma omp for schedule(dynamic)
    for (int64_t i = 0; i < static_cast<int64_t>(tiles.size()); ++i) {
      const Tile& tile = tiles[static_cast<size_t>(i)];
      const FramePiece& piece = p.pieces[tile.piece];
      const uint64_t first_row = uint64_t{piece.first_row} + tile.first;
      const float* w = weight + uint64_t{piece.sequence} * p.out_features * p.w_row_stride;
      const float* b = bias + uint64_t{piece.sequence} * p.out_features;
      float* out = y + first_row * p.y_row_stride;
      // Y = Γ · Wγ^T + X · Wx^T: γ(τ) is a small matrix of its own, the concatenation is never built.
      gamma.resize(tile.rows, g);
      for (uint32_t r = 0; r < tile.rows; ++r) {
        for (uint32_t f = 0; f < g; ++f) gamma(r, f) = time_feature(f, tau[first_row + r]);
      }
      row_stable_gemm_nt(gamma.data(), g, tile.rows, g, w + p.x_features, p.w_row_stride, p.out_features, out,
                         p.y_row_stride, false, scratch);
      if (p.x_features > 0) {
        row_stable_gemm_nt(x + first_row * p.x_row_stride, p.x_row_stride, tile.rows, p.x_features, w, p.w_row_stride,
                           p.out_features, out, p.y_row_stride, true, scratch);
      }
      for (uint32_t r = 0; r < tile.rows; ++r) {
        float* yr = out + uint64_t{r} * p.y_row_stride;
        for (uint32_t c = 0; c < p.out_features; ++c) yr[c] = activate(p.activation, yr[c] + b[c]);
      }
    }
  }
}

void cpu_inr_output(const InrOutputParams& p, const float* y, const float* tau, const float* key_rotations,
                    const float* key_translations, float* rotations, float* translations, float* contacts,
                    int threads) {
#pragma omp parallel for num_threads(threads) schedule(dynamic)
  for (int64_t i = 0; i < static_cast<int64_t>(p.pieces.size()); ++i) {
    const FramePiece& piece = p.pieces[static_cast<size_t>(i)];
    for (uint32_t local = 0; local < piece.rows; ++local) {
      const uint64_t row = uint64_t{piece.first_row} + local;
      const float t = tau[row];
      const float* yr = y + row * p.y_row_stride;
      float s = 1.0f;
      uint32_t key = 0;
      if (t < p.blend_tau) {
        s = smoothstep01(t / p.blend_tau);
      } else if (t > 1.0f - p.blend_tau) {
        s = smoothstep01((1.0f - t) / p.blend_tau);
        key = 1;
      }
      const float* key_r = key_rotations + (uint64_t{piece.sequence} * 2 + key) * p.joints * 9;
      for (uint32_t j = 0; j < p.joints; ++j) {
        Matrix3 r = rotation_from_6d(yr + 6 * j);
        Matrix3 keyed;
        std::copy_n(key_r + 9 * j, 9, keyed.begin());
        if (s == 0.0f) {
          r = keyed;
        } else if (s < 1.0f) {
          r = rotation_from_quaternion(slerp(quaternion_from_rotation(keyed), quaternion_from_rotation(r), s));
        }
        std::copy(r.begin(), r.end(), rotations + (row * p.joints + j) * 9);
      }
      const float* t1 = key_translations + uint64_t{piece.sequence} * 6;
      const float* tT = t1 + 3;
      const float* t_off = yr + 6 * p.joints;
      for (uint32_t c = 0; c < 3; ++c) {
        float v = (1.0f - t) * t1[c] + t * tT[c] + t_off[c];
        const float keyed = key == 0 ? t1[c] : tT[c];
        if (s < 1.0f) v = keyed + s * (v - keyed);
        translations[row * 3 + c] = v;
      }
      for (uint32_t c = 0; c < p.contact_count; ++c) contacts[row * p.contact_count + c] = t_off[3 + c];
    }
  }
}

}  // namespace toho::runtime
