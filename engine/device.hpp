#pragma once
// Everything behind a toho::Context: the instance, the device and queue (owned or borrowed),
// the capability record, the tensor and staging arenas and the pipeline cache.
#include <vulkan/vulkan.h>

#include <memory>

#include "engine/buffer_arena.hpp"
#include "engine/instance.hpp"
#include "engine/pipeline_cache.hpp"
#include "toho/context.hpp"

namespace toho::engine {

class Device {
 public:
  explicit Device(const ContextOptions& options);
  Device(const ExternalHandles& handles, const ContextOptions& options);
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  VkDevice handle() const { return device_; }
  VkPhysicalDevice physical_device() const { return physical_device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  const DeviceCaps& caps() const { return caps_; }
  bool owns_handles() const { return owns_device_; }

  // True when tensors live in device-local memory that the host cannot map: writes and reads
  // go through the staging arena.
  bool uses_staging() const { return staging_arena_ != nullptr; }
  // Shared so that tensors can hold a weak reference and outlive the device harmlessly.
  const std::shared_ptr<BufferArena>& tensor_arena() { return tensor_arena_; }
  BufferArena& staging_arena();
  PipelineCache& pipelines() { return *pipelines_; }

  // The only vkQueueSubmit of the engine: counted, so tests can assert one submit per run.
  void submit(VkCommandBuffer commands, VkFence fence);
  uint64_t submit_count() const { return submit_count_; }

 private:
  void create_arenas(const ContextOptions& options);

  std::unique_ptr<Instance> instance_;
  VkPhysicalDevice physical_device_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  bool owns_device_ = false;
  uint32_t queue_family_ = 0;
  VkQueue queue_ = VK_NULL_HANDLE;
  DeviceCaps caps_;
  // Destroyed before the device (declaration order is reversed on destruction).
  std::unique_ptr<PipelineCache> pipelines_;
  std::shared_ptr<BufferArena> tensor_arena_;
  std::unique_ptr<BufferArena> staging_arena_;
  uint64_t submit_count_ = 0;
};

// The device behind a public Context (declared in toho/context.hpp, defined in engine/context.cpp):
// how a backend made on a Context reaches the engine.
Device& device_of(Context& context);

}  // namespace toho::engine
