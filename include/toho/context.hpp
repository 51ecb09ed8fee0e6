#pragma once
// A Vulkan device to run toho's kernels on. A Context either creates its own instance and
// device, or wraps the handles of a host application (a game engine) without owning them.
//
// A Context is used by one thread at a time. A wrapped Context submits to the host's queue, so
// the host must not use that queue from another thread while a toho call is running.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "toho/device_caps.hpp"

namespace toho {

class Context;
namespace engine {
class Device;
Device& device_of(Context& context);
}  // namespace engine

// Where tensors live. `automatic` maps memory directly on unified-memory devices and uses
// device-local memory with staging copies elsewhere; the other two force one way (tests use
// `staging` to exercise the discrete-GPU path on lavapipe).
enum class MemoryPolicy { automatic, direct, staging };

struct ContextOptions {
  // Index or case-insensitive name substring of the device to use; empty means the
  // TOHO_DEVICE environment variable, and if that is unset too, the best device
  // (discrete GPU > integrated GPU > virtual GPU > CPU device).
  std::string device_selector;
  // Enable VK_LAYER_KHRONOS_validation (with synchronization validation) and report every
  // message to `on_validation_message`. Also enabled by TOHO_VALIDATION=1. Only for a Context
  // that creates its own instance: a wrapped one reports through the host's messenger.
  bool validation = false;
  std::function<void(const std::string&)> on_validation_message;
  MemoryPolicy memory = MemoryPolicy::automatic;
  // Size of one device memory block of the tensor arena; large tensors get a block of their own.
  uint64_t arena_block_bytes = 64ull << 20;
};

// Handles owned by a host application. The device must support Vulkan 1.2 and the queue
// family must support compute. None of them is destroyed by toho.
struct ExternalHandles {
  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  uint32_t queue_family_index = 0;
  VkQueue queue = VK_NULL_HANDLE;
  // The apiVersion the host gave vkCreateInstance (toho needs 1.2 or newer).
  uint32_t instance_api_version = VK_API_VERSION_1_2;
};

class Context {
 public:
  static std::unique_ptr<Context> create(const ContextOptions& options = {});
  static std::unique_ptr<Context> wrap(const ExternalHandles& handles, const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceCaps& caps() const;
  bool owns_handles() const;
  // Submits made to the queue so far (one per flush of recorded work).
  uint64_t submit_count() const;
  // The VkPipelineCache contents, for a host that persists them between runs.
  std::vector<uint8_t> pipeline_cache_data() const;

 private:
  // The engine's device behind this context; internal (engine/device.hpp, engine::device_of).
  friend engine::Device& engine::device_of(Context& context);

  explicit Context(std::unique_ptr<engine::Device> device);
  std::unique_ptr<engine::Device> device_;
};

// Every Vulkan device of this machine (a temporary instance is made to list them).
std::vector<DeviceCaps> list_devices();
// The index `selector` picks out of `devices` (see ContextOptions::device_selector; an empty
// selector means the best device). Throws toho::Error naming the selector if none matches.
size_t select_device(const std::vector<DeviceCaps>& devices, const std::string& selector);

}  // namespace toho
