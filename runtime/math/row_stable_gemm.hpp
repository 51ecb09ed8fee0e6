#pragma once
// Y = X · W^T (or Y += X · W^T) on the cpu backend with each row's bits independent of how many
// rows come with it. Eigen's GEBP kernel handles rows in register blocks of 4 (8 on some
// targets): rows in a full block take one instruction sequence wherever they sit, the
// remainder rows another (and a one-row product takes the GEMV path), and its multi-threaded
// blocking splits the inner dimension differently. So every product here is single-threaded
// (callers run it inside their own parallel region) on a multiple of kRowQuantum rows, the
// last rows padded in scratch. toho upsample's bit-identical frames rest on this.
#include <Eigen/Core>
#include <algorithm>
#include <cstdint>

namespace toho::runtime {

inline constexpr uint32_t kRowQuantum = 8;

struct RowStableScratch {
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> x, y;
};

// x: rows x k (row stride x_stride), w: n x k (row stride w_stride), y: rows x n (y_stride).
inline void row_stable_gemm_nt(const float* x, uint64_t x_stride, uint32_t rows, uint32_t k, const float* w,
                               uint64_t w_stride, uint32_t n, float* y, uint64_t y_stride, bool accumulate,
                               RowStableScratch& scratch) {
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using ConstView = Eigen::Map<const RowMajor, Eigen::Unaligned, Eigen::OuterStride<>>;
  using View = Eigen::Map<RowMajor, Eigen::Unaligned, Eigen::OuterStride<>>;
  const auto stride = [](uint64_t s) { return Eigen::OuterStride<>(static_cast<Eigen::Index>(s)); };
  const ConstView wt(w, n, k, stride(w_stride));
  const uint32_t body = rows - rows % kRowQuantum, tail = rows - body;
  if (body > 0) {
    const ConstView xb(x, body, k, stride(x_stride));
    View yb(y, body, n, stride(y_stride));
    if (accumulate) {
      yb.noalias() += xb * wt.transpose();
    } else {
      yb.noalias() = xb * wt.transpose();
    }
  }
  if (tail == 0) return;
  scratch.x.setZero(kRowQuantum, k);
  for (uint32_t r = 0; r < tail; ++r) {
    std::copy_n(x + uint64_t{body + r} * x_stride, k, scratch.x.row(r).data());
  }
  scratch.y.resize(kRowQuantum, n);
  for (uint32_t r = 0; r < tail; ++r) {
    if (accumulate) {
      std::copy_n(y + uint64_t{body + r} * y_stride, n, scratch.y.row(r).data());
    }
  }
  if (accumulate) {
    scratch.y.bottomRows(kRowQuantum - tail).setZero();
    scratch.y.noalias() += scratch.x * wt.transpose();
  } else {
    scratch.y.noalias() = scratch.x * wt.transpose();
  }
  for (uint32_t r = 0; r < tail; ++r) std::copy_n(scratch.y.row(r).data(), n, y + uint64_t{body + r} * y_stride);
}

}  // namespace toho::runtime
