#pragma once
// Records many dispatches and copies into one command buffer, with the barriers the hazard
// tracker derives, and submits them once with a fence wait. Objects the commands use (tensors,
// staging slices) are kept alive until the GPU is done with them.
#include <vulkan/vulkan.h>

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "engine/buffer_arena.hpp"
#include "engine/hazard_tracker.hpp"
#include "engine/pipeline_cache.hpp"

namespace toho::engine {

class Device;

struct BufferBinding {
  BufferSlice slice;
  bool write = false;
};

class CommandStream {
 public:
  explicit CommandStream(Device& device);
  ~CommandStream();
  CommandStream(const CommandStream&) = delete;
  CommandStream& operator=(const CommandStream&) = delete;

  // Binds `bindings` to 0..n-1 of set 0, pushes `push` and dispatches `groups` workgroups.
  void dispatch(const ComputePipeline& pipeline, std::span<const BufferBinding> bindings,
                std::span<const std::byte> push, std::array<uint32_t, 3> groups);
  void copy(const BufferSlice& src, const BufferSlice& dst, uint64_t bytes);

  void keep_alive(std::shared_ptr<const void> object);
  // Runs after the fence of the submit that carries the commands recorded so far.
  void after_completion(std::function<void()> action);

  bool empty() const { return !recording_; }
  bool touches(const BufferSlice& slice) const;
  // Submits what was recorded (nothing if empty) and waits for it.
  void submit_and_wait();

  uint64_t dispatches_recorded() const { return dispatches_; }
  uint64_t barriers_recorded() const { return barriers_; }

 private:
  void begin_if_needed();
  void record_barriers(const BarrierBatch& batch);
  VkDescriptorSet allocate_descriptor_set(VkDescriptorSetLayout layout);
  void recycle();

  Device& device_;
  VkCommandPool command_pool_ = VK_NULL_HANDLE;
  VkCommandBuffer commands_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  std::vector<VkDescriptorPool> descriptor_pools_;
  size_t current_pool_ = 0;
  bool recording_ = false;
  HazardTracker hazards_;
  std::vector<std::shared_ptr<const void>> kept_alive_;
  std::vector<std::function<void()>> after_completion_;
  uint64_t dispatches_ = 0;
  uint64_t barriers_ = 0;
};

}  // namespace toho::engine
