#pragma once
// Compute pipelines, created once per (shader, specialization constants) and kept for the life
// of the device. Creation goes through one VkPipelineCache, whose data a host can persist.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "kernels/shader_code.hpp"

namespace toho::engine {

struct SpecConstant {
  uint32_t id;
  uint32_t value;  // bools as 0/1, floats by bit pattern
};

// Every toho kernel binds `storage_buffers` storage buffers at set 0, bindings 0..n-1, and takes
// `push_constant_bytes` of push constants.
struct KernelInterface {
  uint32_t storage_buffers = 0;
  uint32_t push_constant_bytes = 0;
};

struct ComputePipeline {
  VkPipeline pipeline = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  KernelInterface interface;
  std::string name;
};

class PipelineCache {
 public:
  PipelineCache(VkDevice device, uint32_t max_push_constant_bytes, uint32_t max_storage_buffers);
  ~PipelineCache();
  PipelineCache(const PipelineCache&) = delete;
  PipelineCache& operator=(const PipelineCache&) = delete;

  const ComputePipeline& get(const kernels::ShaderCode& shader, KernelInterface interface,
                             std::span<const SpecConstant> constants);
  size_t pipeline_count() const { return pipelines_.size(); }
  // "shader/buffers/push bytes/id=value/...": what identifies a pipeline here, for every
  // pipeline created so far (sorted), and for one not created yet.
  std::vector<std::string> keys() const;
  static std::string key_of(const kernels::ShaderCode& shader, KernelInterface interface,
                            std::span<const SpecConstant> constants);
  std::vector<uint8_t> serialized() const;

 private:
  VkShaderModule module_for(const kernels::ShaderCode& shader);
  VkDescriptorSetLayout set_layout_for(uint32_t storage_buffers);
  VkPipelineLayout layout_for(KernelInterface interface);

  VkDevice device_;
  uint32_t max_push_constant_bytes_;
  uint32_t max_storage_buffers_;
  VkPipelineCache cache_ = VK_NULL_HANDLE;
  std::map<const kernels::ShaderCode*, VkShaderModule> modules_;
  std::map<uint32_t, VkDescriptorSetLayout> set_layouts_;
  std::map<std::pair<uint32_t, uint32_t>, VkPipelineLayout> layouts_;
  std::map<std::string, std::unique_ptr<ComputePipeline>> pipelines_;
};

}  // namespace toho::engine
