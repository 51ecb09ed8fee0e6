#pragma once
// What a Vulkan device can do, read once when a Context is made. Kernels choose their variant
// (tile sizes, register vs shared-memory tiling, precision) from this record.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace toho {

enum class DeviceType { other, integrated_gpu, discrete_gpu, virtual_gpu, cpu };

std::string to_string(DeviceType type);

struct MemoryHeapInfo {
  uint64_t size_bytes = 0;
  bool device_local = false;
  bool host_visible = false;  // some memory type of this heap can be mapped
};

struct DeviceCaps {
  std::string name;
  DeviceType type = DeviceType::other;
  uint32_t vendor_id = 0;
  uint32_t device_id = 0;
  uint32_t api_version = 0;  // VK_MAKE_API_VERSION encoding
  std::string driver_name;
  std::string driver_info;

  uint32_t subgroup_size = 0;
  uint32_t max_shared_memory_bytes = 0;
  uint32_t max_workgroup_invocations = 0;
  std::array<uint32_t, 3> max_workgroup_count{};
  uint32_t max_push_constants_bytes = 0;
  uint32_t max_storage_buffers_per_stage = 0;  // maxPerStageDescriptorStorageBuffers
  uint64_t min_storage_buffer_offset_alignment = 0;
  uint64_t max_storage_buffer_range = 0;
  uint64_t max_memory_allocation_bytes = 0;

  bool fp16_storage = false;     // storageBuffer16BitAccess
  bool fp16_arithmetic = false;  // shaderFloat16
  bool int8_storage = false;     // storageBuffer8BitAccess
  bool int8_arithmetic = false;  // shaderInt8

  std::vector<MemoryHeapInfo> heaps;
  // Every device-local heap is host-visible (CPU devices, most integrated GPUs): tensors are
  // mapped directly and no staging copy is needed.
  bool unified_memory = false;

  bool timestamps_on_compute = false;
  float timestamp_period_ns = 0.0f;

  bool is_cpu() const { return type == DeviceType::cpu; }
  bool is_gpu() const {
    return type == DeviceType::discrete_gpu || type == DeviceType::integrated_gpu || type == DeviceType::virtual_gpu;
  }
  std::string api_version_string() const;
};

}  // namespace toho
