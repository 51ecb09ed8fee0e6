#include <algorithm>
#include <cstdlib>
#include <optional>

#include "engine/device.hpp"
#include "engine/query_caps.hpp"
#include "engine/vk_result.hpp"
#include "toho/error.hpp"

namespace toho {
namespace engine {
namespace {

uint32_t find_compute_queue_family(VkPhysicalDevice physical_device) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device, &count, families.data());
  // A compute-only family, where there is one, runs beside a renderer's graphics queue.
  for (uint32_t i = 0; i < count; ++i) {
    if ((families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && !(families[i].queueFlags & VK_QUEUE_GRAPHICS_BIT)) return i;
  }
  for (uint32_t i = 0; i < count; ++i) {
    if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return i;
  }
  throw Error("the selected Vulkan device has no compute queue");
}

bool queue_family_supports_compute(VkPhysicalDevice physical_device, uint32_t family) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device, &count, families.data());
  return family < count && (families[family].queueFlags & VK_QUEUE_COMPUTE_BIT);
}

// The first memory type with all `required` flags that can back our storage buffers.
std::optional<uint32_t> find_memory_type(VkPhysicalDevice physical_device, uint32_t allowed_types,
                                         VkMemoryPropertyFlags required) {
  VkPhysicalDeviceMemoryProperties memory{};
  vkGetPhysicalDeviceMemoryProperties(physical_device, &memory);
  for (uint32_t t = 0; t < memory.memoryTypeCount; ++t) {
    if ((allowed_types & (1u << t)) && (memory.memoryTypes[t].propertyFlags & required) == required) return t;
  }
  return std::nullopt;
}

uint32_t storage_buffer_memory_types(VkDevice device, VkBufferUsageFlags usage) {
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = 4096;
  info.usage = usage;
  VkBuffer probe = VK_NULL_HANDLE;
  TOHO_VK_CHECK(vkCreateBuffer(device, &info, nullptr, &probe));
  VkMemoryRequirements requirements{};
  vkGetBufferMemoryRequirements(device, probe, &requirements);
  vkDestroyBuffer(device, probe, nullptr);
  return requirements.memoryTypeBits;
}

}  // namespace

Device::Device(const ContextOptions& options) {
  const bool validation = options.validation || validation_requested_by_environment();
  instance_ = std::make_unique<Instance>(validation, options.on_validation_message);
  const auto physical_devices = instance_->physical_devices();
  std::vector<DeviceCaps> all_caps;
  for (auto pd : physical_devices) all_caps.push_back(query_device_caps(pd));
  std::string selector = options.device_selector;
  if (selector.empty()) {
    if (const char* env = std::getenv("TOHO_DEVICE")) selector = env;
  }
  const size_t index = select_device(all_caps, selector);
  physical_device_ = physical_devices[index];
  caps_ = all_caps[index];
  if (caps_.api_version < VK_API_VERSION_1_2) {
    throw Error("device \"" + caps_.name + "\" supports Vulkan " + caps_.api_version_string() + "; toho needs 1.2");
  }
  queue_family_ = find_compute_queue_family(physical_device_);

  // Enable the storage and arithmetic features that later kernels may choose from caps.
  VkPhysicalDeviceVulkan12Features features12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  features12.shaderFloat16 = caps_.fp16_arithmetic;
  features12.shaderInt8 = caps_.int8_arithmetic;
  features12.storageBuffer8BitAccess = caps_.int8_storage;
  VkPhysicalDeviceVulkan11Features features11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES};
  features11.storageBuffer16BitAccess = caps_.fp16_storage;
  features11.pNext = &features12;

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue_info{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queue_info.queueFamilyIndex = queue_family_;
  queue_info.queueCount = 1;
  queue_info.pQueuePriorities = &priority;
  VkDeviceCreateInfo device_info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  device_info.pNext = &features11;
  device_info.queueCreateInfoCount = 1;
  device_info.pQueueCreateInfos = &queue_info;
  TOHO_VK_CHECK(vkCreateDevice(physical_device_, &device_info, nullptr, &device_));
  owns_device_ = true;
  vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
  try {
    pipelines_ =
        std::make_unique<PipelineCache>(device_, caps_.max_push_constants_bytes, caps_.max_storage_buffers_per_stage);
    create_arenas(options);
  } catch (...) {
    pipelines_.reset();
    tensor_arena_.reset();
    staging_arena_.reset();
    vkDestroyDevice(device_, nullptr);
    throw;
  }
}

Device::Device(const ExternalHandles& handles, const ContextOptions& options) {
  if (handles.physical_device == VK_NULL_HANDLE) throw Error("ExternalHandles.physical_device is VK_NULL_HANDLE");
  if (handles.device == VK_NULL_HANDLE) throw Error("ExternalHandles.device is VK_NULL_HANDLE");
  if (handles.queue == VK_NULL_HANDLE) throw Error("ExternalHandles.queue is VK_NULL_HANDLE");
  if (handles.instance_api_version < VK_API_VERSION_1_2) {
    throw Error("ExternalHandles.instance_api_version is below Vulkan 1.2, which toho needs");
  }
  instance_ = std::make_unique<Instance>(handles.instance);
  physical_device_ = handles.physical_device;
  device_ = handles.device;
  owns_device_ = false;
  queue_ = handles.queue;
  queue_family_ = handles.queue_family_index;
  caps_ = query_device_caps(physical_device_);
  if (caps_.api_version < VK_API_VERSION_1_2) {
    throw Error("device \"" + caps_.name + "\" supports Vulkan " + caps_.api_version_string() + "; toho needs 1.2");
  }
  if (!queue_family_supports_compute(physical_device_, queue_family_)) {
    throw Error("ExternalHandles.queue_family_index " + std::to_string(queue_family_) +
                " is not a compute queue family of \"" + caps_.name + "\"");
  }
  // We cannot know which optional features the host enabled on its device.
  caps_.fp16_storage = caps_.fp16_arithmetic = caps_.int8_storage = caps_.int8_arithmetic = false;
  pipelines_ =
      std::make_unique<PipelineCache>(device_, caps_.max_push_constants_bytes, caps_.max_storage_buffers_per_stage);
  create_arenas(options);
}

Device::~Device() {
  if (device_ != VK_NULL_HANDLE) vkDeviceWaitIdle(device_);
  pipelines_.reset();
  tensor_arena_.reset();
  staging_arena_.reset();
  if (owns_device_) vkDestroyDevice(device_, nullptr);
}

void Device::create_arenas(const ContextOptions& options) {
  const VkBufferUsageFlags usage =
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  const uint32_t allowed = storage_buffer_memory_types(device_, usage);
  const uint64_t alignment = std::max<uint64_t>(16, caps_.min_storage_buffer_offset_alignment);
  const auto host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  const auto mappable_device_local =
      find_memory_type(physical_device_, allowed, host | VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  const auto mappable =
      mappable_device_local ? mappable_device_local : find_memory_type(physical_device_, allowed, host);
  const auto device_local = find_memory_type(physical_device_, allowed, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  if (!mappable) throw Error("device \"" + caps_.name + "\" has no host-visible coherent memory for storage buffers");

  bool direct = false;
  switch (options.memory) {
    case MemoryPolicy::automatic:
      direct = caps_.unified_memory || !device_local;
      break;
    case MemoryPolicy::direct:
      direct = true;
      break;
    case MemoryPolicy::staging:
      direct = false;
      break;
  }
  ArenaConfig tensors{"tensor arena", direct ? *mappable : *device_local, direct, usage, options.arena_block_bytes,
                      alignment,      caps_.max_memory_allocation_bytes};
  if (!direct && !device_local)
    throw Error("device \"" + caps_.name + "\" has no device-local memory for storage buffers");
  tensor_arena_ = std::make_shared<BufferArena>(device_, tensors);
  if (!direct) {
    ArenaConfig staging{"staging arena",
                        *mappable,
                        true,
                        usage,
                        options.arena_block_bytes,
                        alignment,
                        caps_.max_memory_allocation_bytes};
    staging_arena_ = std::make_unique<BufferArena>(device_, staging);
  }
}

BufferArena& Device::staging_arena() {
  if (!staging_arena_) throw Error("internal: staging arena requested on a device that maps tensors directly");
  return *staging_arena_;
}

void Device::submit(VkCommandBuffer commands, VkFence fence) {
  VkSubmitInfo info{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  info.commandBufferCount = 1;
  info.pCommandBuffers = &commands;
  TOHO_VK_CHECK(vkQueueSubmit(queue_, 1, &info, fence));
  ++submit_count_;
}

}  // namespace engine

Context::Context(std::unique_ptr<engine::Device> device) : device_(std::move(device)) {}

engine::Device& engine::device_of(Context& context) { return *context.device_; }
Context::~Context() = default;

std::unique_ptr<Context> Context::create(const ContextOptions& options) {
  return std::unique_ptr<Context>(new Context(std::make_unique<engine::Device>(options)));
}

std::unique_ptr<Context> Context::wrap(const ExternalHandles& handles, const ContextOptions& options) {
  return std::unique_ptr<Context>(new Context(std::make_unique<engine::Device>(handles, options)));
}

const DeviceCaps& Context::caps() const { return device_->caps(); }
bool Context::owns_handles() const { return device_->owns_handles(); }
uint64_t Context::submit_count() const { return device_->submit_count(); }
std::vector<uint8_t> Context::pipeline_cache_data() const { return device_->pipelines().serialized(); }

std::vector<DeviceCaps> list_devices() {
  engine::Instance instance(false, {});
  std::vector<DeviceCaps> devices;
  for (auto pd : instance.physical_devices()) devices.push_back(engine::query_device_caps(pd));
  return devices;
}

}  // namespace toho
