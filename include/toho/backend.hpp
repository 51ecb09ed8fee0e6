#pragma once
// A backend runs ops on tensors it owns. Two exist: `cpu` (Eigen, multi-threaded: the
// reference of every kernel and a real backend for machines without a GPU) and `vulkan` (the
// hand-written compute shaders). Ops are recorded in order; the Vulkan backend batches them
// into one command buffer that is submitted when the host next reads a tensor, or on finish().
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "toho/body_ops.hpp"
#include "toho/context.hpp"
#include "toho/inr_ops.hpp"
#include "toho/linear.hpp"
#include "toho/object_ops.hpp"
#include "toho/refine_ops.hpp"
#include "toho/request_ops.hpp"
#include "toho/tensor.hpp"

namespace toho {

enum class BackendKind { cpu, vulkan };

struct LinearOperands {
  const Tensor* x = nullptr;
  const Tensor* weight = nullptr;
  const Tensor* bias = nullptr;      // required when params.has_bias
  const Tensor* residual = nullptr;  // required when params.residual != none; may be y itself
  Tensor* y = nullptr;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual BackendKind kind() const = 0;
  virtual std::string name() const = 0;

  virtual Tensor create_tensor(size_t elements) = 0;
  // Host -> tensor; `data` may be shorter than the tensor (the rest keeps its contents).
  virtual void write(const Tensor& tensor, std::span<const float> data) = 0;
  // Tensor -> host; waits for every recorded op that the result depends on.
  virtual void read(const Tensor& tensor, std::span<float> data) = 0;

  virtual void linear(const LinearParams& params, const LinearOperands& operands) = 0;
  virtual void fmm_synthesize(const FmmParams& params, const FmmOperands& operands) = 0;
  virtual void inr_layer(const InrLayerParams& params, const InrLayerOperands& operands) = 0;
  virtual void inr_output(const InrOutputParams& params, const InrOutputOperands& operands) = 0;
  virtual void rot6d_to_matrix(const Rot6dParams& params, const Rot6dOperands& operands) = 0;
  virtual void forward_kinematics(const ForwardKinematicsParams& params, const ForwardKinematicsOperands& operands) = 0;
  virtual void skin(const SkinParams& params, const SkinOperands& operands) = 0;
  virtual void bps_encode(const BpsParams& params, const BpsOperands& operands) = 0;
  virtual void object_motion(const ObjectMotionParams& params, const ObjectMotionOperands& operands) = 0;
  virtual void object_placement(const ObjectPlacementParams& params, const ObjectPlacementOperands& operands) = 0;
  virtual void segment_keyframes(const SegmentKeyframesParams& params, const SegmentKeyframesOperands& operands) = 0;
  virtual void segment_to_canonical(const SegmentToCanonicalParams& params,
                                    const SegmentToCanonicalOperands& operands) = 0;
  virtual void refine_pose(const RefinePoseParams& params, const RefinePoseOperands& operands) = 0;
  virtual void attach_object(const AttachObjectParams& params, const AttachObjectOperands& operands) = 0;

  // Runs everything recorded so far and waits for it.
  virtual void finish() = 0;
  // Starts everything recorded so far without waiting (Vulkan: one submit; the cpu backend has
  // already run it). Reading a tensor then waits only for the work it depends on, so the host
  // can read one chunk's results while the device runs the next chunk.
  virtual void flush() = 0;

  // The largest tensor, in bytes, one op may take (Vulkan: maxStorageBufferRange, 128 MiB on
  // lavapipe). Callers with more data split it, as the inbetweener groups its sequences.
  virtual uint64_t max_op_tensor_bytes() const = 0;
};

struct CpuBackendOptions {
  int threads = 0;  // 0: every hardware thread
};

// Which linear kernel the Vulkan backend runs. `automatic` chooses from the device's
// capability record: register tiles on CPU-type devices, shared-memory tiles on GPUs.
enum class LinearVariant { automatic, register_tile, shared_tile };
std::string to_string(LinearVariant variant);

struct VulkanBackendOptions {
  LinearVariant linear_variant = LinearVariant::automatic;
};

std::unique_ptr<Backend> make_cpu_backend(const CpuBackendOptions& options = {});
// The backend keeps a reference to `context`, which must outlive it.
std::unique_ptr<Backend> make_vulkan_backend(Context& context, const VulkanBackendOptions& options = {});

}  // namespace toho
