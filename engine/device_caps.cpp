#include <algorithm>
#include <cstring>

#include "engine/query_caps.hpp"

namespace toho {

std::string to_string(DeviceType type) {
  switch (type) {
    case DeviceType::integrated_gpu:
      return "integrated_gpu";
    case DeviceType::discrete_gpu:
      return "discrete_gpu";
    case DeviceType::virtual_gpu:
      return "virtual_gpu";
    case DeviceType::cpu:
      return "cpu";
    case DeviceType::other:
      break;
  }
  return "other";
}

std::string DeviceCaps::api_version_string() const {
  return std::to_string(VK_API_VERSION_MAJOR(api_version)) + "." + std::to_string(VK_API_VERSION_MINOR(api_version)) +
         "." + std::to_string(VK_API_VERSION_PATCH(api_version));
}

namespace engine {
namespace {

DeviceType device_type(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return DeviceType::integrated_gpu;
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return DeviceType::discrete_gpu;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return DeviceType::virtual_gpu;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return DeviceType::cpu;
    default:
      return DeviceType::other;
  }
}

void read_memory(VkPhysicalDevice physical_device, DeviceCaps& caps) {
  VkPhysicalDeviceMemoryProperties memory{};
  vkGetPhysicalDeviceMemoryProperties(physical_device, &memory);
  caps.heaps.resize(memory.memoryHeapCount);
  for (uint32_t h = 0; h < memory.memoryHeapCount; ++h) {
    caps.heaps[h].size_bytes = memory.memoryHeaps[h].size;
    caps.heaps[h].device_local = (memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) != 0;
  }
  for (uint32_t t = 0; t < memory.memoryTypeCount; ++t) {
    if (memory.memoryTypes[t].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
      caps.heaps[memory.memoryTypes[t].heapIndex].host_visible = true;
    }
  }
  bool any_device_local = false;
  bool all_device_local_visible = true;
  for (const auto& heap : caps.heaps) {
    if (!heap.device_local) continue;
    any_device_local = true;
    all_device_local_visible = all_device_local_visible && heap.host_visible;
  }
  // A discrete GPU with resizable BAR maps its VRAM too, but host reads of it are uncached:
  // it still wants staging, so only CPU and integrated devices count as unified.
  const bool shares_host_memory = caps.type == DeviceType::cpu || caps.type == DeviceType::integrated_gpu;
  caps.unified_memory = shares_host_memory && any_device_local && all_device_local_visible;
}

}  // namespace

DeviceCaps query_device_caps(VkPhysicalDevice physical_device) {
  DeviceCaps caps;
  VkPhysicalDeviceProperties basic{};
  vkGetPhysicalDeviceProperties(physical_device, &basic);
  caps.name = basic.deviceName;
  caps.type = device_type(basic.deviceType);
  caps.vendor_id = basic.vendorID;
  caps.device_id = basic.deviceID;
  caps.api_version = basic.apiVersion;
  caps.max_shared_memory_bytes = basic.limits.maxComputeSharedMemorySize;
  caps.max_workgroup_invocations = basic.limits.maxComputeWorkGroupInvocations;
  std::copy(std::begin(basic.limits.maxComputeWorkGroupCount), std::end(basic.limits.maxComputeWorkGroupCount),
            caps.max_workgroup_count.begin());
  caps.max_push_constants_bytes = basic.limits.maxPushConstantsSize;
  caps.max_storage_buffers_per_stage = basic.limits.maxPerStageDescriptorStorageBuffers;
  caps.min_storage_buffer_offset_alignment = basic.limits.minStorageBufferOffsetAlignment;
  caps.max_storage_buffer_range = basic.limits.maxStorageBufferRange;
  caps.timestamp_period_ns = basic.limits.timestampPeriod;
  caps.timestamps_on_compute = basic.limits.timestampComputeAndGraphics == VK_TRUE;

  if (basic.apiVersion >= VK_API_VERSION_1_2) {
    VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
    VkPhysicalDeviceMaintenance3Properties maintenance3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
    VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
    subgroup.pNext = &maintenance3;
    maintenance3.pNext = &driver;
    VkPhysicalDeviceProperties2 properties{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    properties.pNext = &subgroup;
    vkGetPhysicalDeviceProperties2(physical_device, &properties);
    caps.subgroup_size = subgroup.subgroupSize;
    caps.max_memory_allocation_bytes = maintenance3.maxMemoryAllocationSize;
    caps.driver_name = driver.driverName;
    caps.driver_info = driver.driverInfo;

    VkPhysicalDeviceVulkan12Features features12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceVulkan11Features features11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES};
    features11.pNext = &features12;
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    features.pNext = &features11;
    vkGetPhysicalDeviceFeatures2(physical_device, &features);
    caps.fp16_storage = features11.storageBuffer16BitAccess == VK_TRUE;
    caps.fp16_arithmetic = features12.shaderFloat16 == VK_TRUE;
    caps.int8_storage = features12.storageBuffer8BitAccess == VK_TRUE;
    caps.int8_arithmetic = features12.shaderInt8 == VK_TRUE;
  }
  read_memory(physical_device, caps);
  return caps;
}

}  // namespace engine
}  // namespace toho
