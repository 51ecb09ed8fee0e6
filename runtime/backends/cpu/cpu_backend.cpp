// The cpu backend: Eigen GEMMs with a fused bias/activation/residual epilogue, threaded with
// OpenMP across batch items (or inside one large GEMM when the batch shares its weights).
#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstring>
#include <limits>
#include <vector>

#include "runtime/backends/cpu/host_buffer_pool.hpp"
#include "runtime/core/tensor_storage.hpp"
#include "runtime/math/activation.hpp"
#include "runtime/math/row_stable_gemm.hpp"
#include "runtime/ops/body/body_validation.hpp"
#include "runtime/ops/body/cpu_body_ops.hpp"
#include "runtime/ops/inr/cpu_inr_ops.hpp"
#include "runtime/ops/inr/inr_validation.hpp"
#include "runtime/ops/linear/linear_validation.hpp"
#include "runtime/ops/object/cpu_object_ops.hpp"
#include "runtime/ops/object/object_validation.hpp"
#include "runtime/ops/refine/cpu_refine_ops.hpp"
#include "runtime/ops/refine/refine_validation.hpp"
#include "runtime/ops/request/cpu_request_ops.hpp"
#include "runtime/ops/request/request_validation.hpp"
#include "toho/error.hpp"

namespace toho {
namespace runtime {
namespace {

class CpuTensorStorage final : public TensorStorage {
 public:
  CpuTensorStorage(const void* owner, size_t elements, std::shared_ptr<HostBufferPool> pool)
      : TensorStorage(owner, elements), pool_(std::move(pool)), buffer_(pool_->take(elements)) {}
  ~CpuTensorStorage() override { pool_->give(std::move(buffer_), elements()); }
  float* data() const { return buffer_.get(); }

 private:
  std::shared_ptr<HostBufferPool> pool_;  // shared: a tensor may outlive its backend
  std::unique_ptr<float[]> buffer_;
};

// Released buffers kept for reuse, up to this many bytes (see host_buffer_pool.hpp).
constexpr size_t kMaxCachedHostBytes = 4ull << 30;

class CpuBackend final : public Backend {
 public:
  explicit CpuBackend(const CpuBackendOptions& options)
      : threads_(options.threads > 0 ? options.threads : omp_get_max_threads()),
        pool_(std::make_shared<HostBufferPool>(kMaxCachedHostBytes)) {}

  BackendKind kind() const override { return BackendKind::cpu; }
  std::string name() const override { return "cpu (Eigen, " + std::to_string(threads_) + " threads)"; }

  Tensor create_tensor(size_t elements) override {
    if (elements == 0) throw Error("cpu backend: cannot create a tensor of 0 elements");
    return Tensor(std::make_shared<CpuTensorStorage>(this, elements, pool_));
  }

  void write(const Tensor& tensor, std::span<const float> data) override {
    auto& storage = static_cast<CpuTensorStorage&>(checked_host_transfer(tensor, this, data.size(), "cpu", "write"));
    std::copy(data.begin(), data.end(), storage.data());
  }

  void read(const Tensor& tensor, std::span<float> data) override {
    const auto& storage =
        static_cast<CpuTensorStorage&>(checked_host_transfer(tensor, this, data.size(), "cpu", "read"));
    std::copy_n(storage.data(), data.size(), data.begin());
  }

  void linear(const LinearParams& requested, const LinearOperands& ops) override {
    const LinearLayout checked = resolve_linear_layout(requested);
    validate_linear_operands(requested, checked, ops, this, "cpu");
    const LinearParams p = fold_shared_weight_batch(requested);
    const LinearLayout l = resolve_linear_layout(p);
    const float* x = data_of(*ops.x);
    const float* w = data_of(*ops.weight);
    const float* bias = p.has_bias ? data_of(*ops.bias) : nullptr;
    const float* residual = p.residual != ResidualMode::none ? data_of(*ops.residual) : nullptr;
    float* y = data_of(*ops.y);
    // A residual that is y itself must be read before the GEMM overwrites it: the product then
    // goes to a scratch matrix.
    const bool residual_is_y = residual == y;

    // Rows [begin, end) of X[b] W[b]^T into y's item b (or scratch), as row_stable_gemm_nt does
    // it: a row's bits do not depend on the batch it came in. Returns where the product is and
    // its row stride.
    auto product_of_rows = [&](uint32_t b, uint32_t begin, uint32_t end, std::vector<float>& scratch,
                               RowStableScratch& gemm) -> std::pair<float*, uint64_t> {
      const uint32_t rows = end - begin;
      float* product = y + b * l.y_item_stride + uint64_t{begin} * l.y_row_stride;
      uint64_t stride = l.y_row_stride;
      if (residual_is_y) {
        scratch.resize(uint64_t{rows} * p.out_features);
        product = scratch.data();
        stride = p.out_features;
      }
      row_stable_gemm_nt(x + b * l.x_item_stride + uint64_t{begin} * l.x_row_stride, l.x_row_stride, rows,
                         p.in_features, w + b * l.w_item_stride, l.w_row_stride, p.out_features, product, stride, false,
                         gemm);
      return {product, stride};
    };

    if (p.batch == 1) {
      // One item: its rows split across the threads, one block each (whole register blocks).
      const uint32_t quanta = (p.rows + kRowQuantum - 1) / kRowQuantum;
      const int blocks = static_cast<int>(std::clamp<uint32_t>(quanta, 1, static_cast<uint32_t>(threads_)));
#pragma omp parallel num_threads(threads_)
      {
        std::vector<float> scratch;
        RowStableScratch gemm;
#pragma omp for schedule(static)
        for (int c = 0; c < blocks; ++c) {
          const auto block_rows = [&](int k) {
            return std::min<uint32_t>(p.rows, static_cast<uint32_t>(uint64_t{quanta} * static_cast<uint64_t>(k) /
                                                                    static_cast<uint64_t>(blocks)) *
                                                  kRowQuantum);
          };
          const uint32_t begin = block_rows(c), end = block_rows(c + 1);
          if (begin == end) continue;
          const auto [product, stride] = product_of_rows(0, begin, end, scratch, gemm);
          epilogue(p, l, 0, begin, end, product, stride, bias, residual, y);
        }
      }
      return;
    }
    // Many items: one thread per item, each GEMM single-threaded (Eigen does not nest threads).
#pragma omp parallel num_threads(threads_)
    {
      std::vector<float> scratch;
      RowStableScratch gemm;
#pragma omp for schedule(static)
      for (int64_t b = 0; b < int64_t{p.batch}; ++b) {
        const auto item = static_cast<uint32_t>(b);
        const auto [product, stride] = product_of_rows(item, 0, p.rows, scratch, gemm);
        epilogue(p, l, item, 0, p.rows, product, stride, bias, residual, y + item * l.y_item_stride);
      }
    }
  }

  void fmm_synthesize(const FmmParams& p, const FmmOperands& o) override {
    validate_fmm(p, o, this, "cpu");
    cpu_fmm_synthesize(p, data_of(*o.connector), data_of(*o.w_shared), data_of(*o.b_shared), data_of(*o.weight),
                       data_of(*o.bias), threads_);
  }

  void inr_layer(const InrLayerParams& p, const InrLayerOperands& o) override {
    validate_inr_layer(p, o, this, "cpu");
    cpu_inr_layer(p, p.x_features > 0 ? data_of(*o.x) : nullptr, data_of(*o.tau), data_of(*o.weight), data_of(*o.bias),
                  data_of(*o.y), threads_);
  }

  void inr_output(const InrOutputParams& p, const InrOutputOperands& o) override {
    validate_inr_output(p, o, this, "cpu");
    cpu_inr_output(p, data_of(*o.y), data_of(*o.tau), data_of(*o.key_rotations), data_of(*o.key_translations),
                   data_of(*o.rotations), data_of(*o.translations),
                   p.contact_count > 0 ? data_of(*o.contacts) : nullptr, threads_);
  }

  void rot6d_to_matrix(const Rot6dParams& p, const Rot6dOperands& o) override {
    validate_rot6d(p, o, this, "cpu");
    cpu_rot6d_to_matrix(p, data_of(*o.rot6d), data_of(*o.matrices), threads_);
  }

  void forward_kinematics(const ForwardKinematicsParams& p, const ForwardKinematicsOperands& o) override {
    validate_forward_kinematics(p, o, this, "cpu");
    cpu_forward_kinematics(p, data_of(*o.rotations), data_of(*o.translations), data_of(*o.rest_joints),
                           data_of(*o.joints), data_of(*o.transforms),
                           p.pose_features ? data_of(*o.pose_features) : nullptr, threads_);
  }

  void skin(const SkinParams& p, const SkinOperands& o) override {
    validate_skin(p, o, this, "cpu");
    // Joint ids are uint32 words stored bit for bit in the float tensor.
    const auto* joints = reinterpret_cast<const uint32_t*>(data_of(*o.influence_joints));
    cpu_skin(p, data_of(*o.shaped), joints, data_of(*o.influence_weights),
             p.pose_offsets ? data_of(*o.pose_offsets) : nullptr, data_of(*o.transforms), data_of(*o.posed), threads_);
  }

  void bps_encode(const BpsParams& p, const BpsOperands& o) override {
    validate_bps(p, o, this, "cpu");
    cpu_bps_encode(p, data_of(*o.points), data_of(*o.rotations), data_of(*o.basis), data_of(*o.out), threads_);
  }

  void object_motion(const ObjectMotionParams& p, const ObjectMotionOperands& o) override {
    validate_object_motion(p, o, this, "cpu");
    cpu_object_motion(p, data_of(*o.markers), data_of(*o.touch_objects), data_of(*o.rotations),
                      data_of(*o.translations), threads_);
  }

  void object_placement(const ObjectPlacementParams& p, const ObjectPlacementOperands& o) override {
    validate_object_placement(p, o, this, "cpu");
    cpu_object_placement(p, data_of(*o.sampler_out), data_of(*o.initial), data_of(*o.goal_input),
                         data_of(*o.bps_rotations));
  }

  void segment_keyframes(const SegmentKeyframesParams& p, const SegmentKeyframesOperands& o) override {
    validate_segment_keyframes(p, o, this, "cpu");
    cpu_segment_keyframes(p, data_of(*o.goal_out), data_of(*o.start), data_of(*o.rest_joints), data_of(*o.x_h),
                          data_of(*o.key_rotations), data_of(*o.key_translations), data_of(*o.frames));
  }

  void refine_pose(const RefinePoseParams& p, const RefinePoseOperands& o) override {
    validate_refine_pose(p, o, this, "cpu");
    const RefinePoseArrays arrays{data_of(*o.joints),      data_of(*o.transforms),
                                  data_of(*o.markers),     data_of(*o.contacts),
                                  data_of(*o.time),        data_of(*o.touch_objects),
                                  data_of(*o.sampler_out), p.object_points > 0 ? data_of(*o.object_points) : nullptr,
                                  data_of(*o.rotations),   data_of(*o.translations),
                                  data_of(*o.plan),        data_of(*o.summary)};
    cpu_refine_pose(p, arrays, threads_);
  }

  void attach_object(const AttachObjectParams& p, const AttachObjectOperands& o) override {
    validate_attach_object(p, o, this, "cpu");
    cpu_attach_object(p, data_of(*o.joints), data_of(*o.transforms), data_of(*o.touch_objects), data_of(*o.rotations),
                      data_of(*o.translations), threads_);
  }

  void segment_to_canonical(const SegmentToCanonicalParams& p, const SegmentToCanonicalOperands& o) override {
    validate_segment_to_canonical(p, o, this, "cpu");
    cpu_segment_to_canonical(p, data_of(*o.frames), data_of(*o.rest_joints), data_of(*o.rotations),
                             data_of(*o.translations), threads_);
  }

  void finish() override {}
  void flush() override {}

  uint64_t max_op_tensor_bytes() const override { return std::numeric_limits<uint64_t>::max(); }

 private:
  // y = act(product + bias (+ residual)) (+ residual), rows [row_begin, row_end) of item b.
  static void epilogue(const LinearParams& p, const LinearLayout& l, uint32_t b, uint32_t row_begin, uint32_t row_end,
                       const float* product, uint64_t product_stride, const float* bias, const float* residual,
                       float* yb) {
    const float* bias_b = bias ? bias + b * l.bias_item_stride : nullptr;
    const float* residual_b = residual ? residual + b * l.y_item_stride : nullptr;
    for (uint32_t r = row_begin; r < row_end; ++r) {
      const float* in = product + uint64_t{r - row_begin} * product_stride;  // product starts at row_begin
      float* out = yb + r * l.y_row_stride;
      const float* res = residual_b ? residual_b + r * l.y_row_stride : nullptr;
      for (uint32_t c = 0; c < p.out_features; ++c) {
        float v = in[c];
        if (bias_b) v += bias_b[c];
        if (p.residual == ResidualMode::before_activation) v += res[c];
        v = activate(p.activation, v);
        if (p.residual == ResidualMode::after_activation) v = res[c] + p.residual_scale * v;
        out[c] = v;
      }
    }
  }

  float* data_of(const Tensor& tensor) const { return static_cast<CpuTensorStorage&>(*tensor.storage()).data(); }

  int threads_;
  std::shared_ptr<HostBufferPool> pool_;
};

}  // namespace
}  // namespace runtime

std::unique_ptr<Backend> make_cpu_backend(const CpuBackendOptions& options) {
  return std::make_unique<runtime::CpuBackend>(options);
}

}  // namespace toho
