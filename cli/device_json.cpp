#include "cli/device_json.hpp"

namespace toho::cli {

nlohmann::json device_json(const DeviceCaps& caps) {
  nlohmann::json heaps = nlohmann::json::array();
  for (const auto& heap : caps.heaps) {
    heaps.push_back(
        {{"size_bytes", heap.size_bytes}, {"device_local", heap.device_local}, {"host_visible", heap.host_visible}});
  }
  return {
      {"name", caps.name},
      {"type", to_string(caps.type)},
      {"vendor_id", caps.vendor_id},
      {"device_id", caps.device_id},
      {"api_version", caps.api_version_string()},
      {"driver", caps.driver_name},
      {"driver_info", caps.driver_info},
      {"subgroup_size", caps.subgroup_size},
      {"max_shared_memory_bytes", caps.max_shared_memory_bytes},
      {"max_workgroup_invocations", caps.max_workgroup_invocations},
      {"max_workgroup_count", caps.max_workgroup_count},
      {"max_push_constants_bytes", caps.max_push_constants_bytes},
      {"max_storage_buffers_per_stage", caps.max_storage_buffers_per_stage},
      {"min_storage_buffer_offset_alignment", caps.min_storage_buffer_offset_alignment},
      {"max_storage_buffer_range", caps.max_storage_buffer_range},
      {"max_memory_allocation_bytes", caps.max_memory_allocation_bytes},
      {"fp16_storage", caps.fp16_storage},
      {"fp16_arithmetic", caps.fp16_arithmetic},
      {"int8_storage", caps.int8_storage},
      {"int8_arithmetic", caps.int8_arithmetic},
      {"unified_memory", caps.unified_memory},
      {"memory_heaps", heaps},
  };
}

}  // namespace toho::cli
