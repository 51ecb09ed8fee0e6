#include "runtime/vulkan_backend.hpp"

#include <cstring>

#include "runtime/linear_validation.hpp"
#include "runtime/tensor_storage.hpp"
#include "toho/error.hpp"

namespace toho {
namespace runtime {
namespace {

class VulkanTensorStorage final : public TensorStorage {
 public:
  VulkanTensorStorage(const void* owner, size_t elements, const std::shared_ptr<engine::BufferArena>& arena,
                      engine::BufferSlice slice)
      : TensorStorage(owner, elements), arena_(arena), slice_(slice) {}
  // A tensor that outlives its Context finds the arena gone: its memory went with the device.
  ~VulkanTensorStorage() override {
    if (auto arena = arena_.lock()) arena->release(slice_);
  }
  const engine::BufferSlice& slice() const { return slice_; }

 private:
  std::weak_ptr<engine::BufferArena> arena_;
  engine::BufferSlice slice_;
};

// Operands reach here validated (present, made by this backend): a plain cast.
const engine::BufferSlice& slice_of(const Tensor* tensor) {
  return static_cast<const VulkanTensorStorage&>(*tensor->storage()).slice();
}

std::span<const std::byte> bytes_of(const LinearPushConstants& push) {
  return {reinterpret_cast<const std::byte*>(&push), sizeof(push)};
}

}  // namespace

VulkanBackend::VulkanBackend(Context& context, const VulkanBackendOptions& options, const LinearTiling& tiling)
    : context_(context), device_(context.device()), options_(options), tiling_(tiling), stream_(device_) {}

std::string VulkanBackend::name() const {
  return "vulkan (" + device_.caps().name + ", linear " +
         to_string(resolve_linear_variant(device_.caps(), options_.linear_variant)) + ")";
}

Tensor VulkanBackend::create_tensor(size_t elements) {
  if (elements == 0) throw Error("vulkan backend: cannot create a tensor of 0 elements");
  const auto& arena = device_.tensor_arena();
  const engine::BufferSlice slice = arena->allocate(elements * sizeof(float));
  auto storage = std::make_shared<VulkanTensorStorage>(this, elements, arena, slice);
  // New tensors read as zeros on every path, like the cpu backend's.
  if (slice.mapped) {
    std::memset(slice.mapped + slice.offset, 0, slice.size);
  } else {
    std::vector<float> zeros(elements, 0.0f);
    write(Tensor(storage), zeros);
  }
  return Tensor(std::move(storage));
}

void VulkanBackend::write(const Tensor& tensor, std::span<const float> data) {
  const auto& slice =
      static_cast<VulkanTensorStorage&>(checked_host_transfer(tensor, this, data.size(), "vulkan", "write")).slice();
  if (data.empty()) return;
  const uint64_t bytes = data.size_bytes();
  if (slice.mapped) {
    // Recorded commands that use this tensor must see the old contents: run them first.
    if (stream_.touches(slice)) stream_.submit_and_wait();
    std::memcpy(slice.mapped + slice.offset, data.data(), bytes);
    return;
  }
  auto& staging = device_.staging_arena();
  const engine::BufferSlice upload = staging.allocate(bytes);
  std::memcpy(upload.mapped + upload.offset, data.data(), bytes);
  stream_.copy(upload, slice, bytes);
  stream_.after_completion([&staging, upload] { staging.release(upload); });
}

void VulkanBackend::read(const Tensor& tensor, std::span<float> data) {
  const auto& slice =
      static_cast<VulkanTensorStorage&>(checked_host_transfer(tensor, this, data.size(), "vulkan", "read")).slice();
  if (data.empty()) return;
  const uint64_t bytes = data.size_bytes();
  if (slice.mapped) {
    if (stream_.touches(slice)) stream_.submit_and_wait();
    std::memcpy(data.data(), slice.mapped + slice.offset, bytes);
    return;
  }
  auto& staging = device_.staging_arena();
  const engine::BufferSlice download = staging.allocate(bytes);
  stream_.copy(slice, download, bytes);
  try {
    stream_.submit_and_wait();
  } catch (...) {
    staging.release(download);
    throw;
  }
  std::memcpy(data.data(), download.mapped + download.offset, bytes);
  staging.release(download);
}

LinearPlan VulkanBackend::plan(const LinearParams& params) const {
  return plan_linear(device_.caps(), options_.linear_variant, tiling_, params);
}

void VulkanBackend::linear(const LinearParams& params, const LinearOperands& ops) {
  const LinearLayout layout = resolve_linear_layout(params);
  validate_linear_operands(params, layout, ops, this, "vulkan");
  LinearPlan linear_plan = plan(params);
  const auto& pipeline =
      device_.pipelines().get(*linear_plan.shader, linear_plan.interface, linear_plan.constants);

  // Unused bindings get x: a valid, read-only buffer the kernel never touches.
  const auto& x = slice_of(ops.x);
  const engine::BufferBinding bindings[] = {
      {x, false},
      {slice_of(ops.weight), false},
      {params.has_bias ? slice_of(ops.bias) : x, false},
      {params.residual != ResidualMode::none ? slice_of(ops.residual) : x, false},
      {slice_of(ops.y), true},
  };
  for (uint32_t first = 0; first < linear_plan.items; first += linear_plan.items_per_dispatch) {
    linear_plan.push.item_base = first;
    const uint32_t items = std::min(linear_plan.items_per_dispatch, linear_plan.items - first);
    stream_.dispatch(pipeline, bindings, bytes_of(linear_plan.push), {linear_plan.groups_x, items, 1});
  }
  for (const Tensor* t : {ops.x, ops.weight, ops.bias, ops.residual, static_cast<const Tensor*>(ops.y)}) {
    if (t != nullptr) stream_.keep_alive(t->shared_storage());
  }
}

void VulkanBackend::finish() { stream_.submit_and_wait(); }

}  // namespace runtime

std::unique_ptr<Backend> make_vulkan_backend(Context& context, const VulkanBackendOptions& options) {
  return std::make_unique<runtime::VulkanBackend>(context, options);
}

}  // namespace toho
