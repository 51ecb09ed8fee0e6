#pragma once
// What a Vulkan backend tensor is: a slice of the device's tensor arena, given back when the
// last Tensor handle (or the command stream keeping it alive) lets go.
#include <memory>

#include "engine/buffer_arena.hpp"
#include "runtime/core/tensor_storage.hpp"

namespace toho::runtime {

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
inline const engine::BufferSlice& slice_of(const Tensor* tensor) {
  return static_cast<const VulkanTensorStorage&>(*tensor->storage()).slice();
}

}  // namespace toho::runtime
