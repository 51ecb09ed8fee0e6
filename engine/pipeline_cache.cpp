#include "engine/pipeline_cache.hpp"

#include <algorithm>

#include "engine/vk_result.hpp"
#include "toho/error.hpp"

namespace toho::engine {
namespace {

std::vector<SpecConstant> sorted_constants(std::span<const SpecConstant> constants) {
  std::vector<SpecConstant> sorted(constants.begin(), constants.end());
  std::sort(sorted.begin(), sorted.end(), [](const SpecConstant& a, const SpecConstant& b) { return a.id < b.id; });
  return sorted;
}

}  // namespace

std::string PipelineCache::key_of(const kernels::ShaderCode& shader, KernelInterface interface,
                                  std::span<const SpecConstant> constants) {
  std::string key = shader.name;
  for (uint32_t part : {interface.storage_buffers, interface.push_constant_bytes})
    key.append("/").append(std::to_string(part));
  for (const auto& c : sorted_constants(constants))
    key.append("/").append(std::to_string(c.id)).append("=").append(std::to_string(c.value));
  return key;
}

std::vector<std::string> PipelineCache::keys() const {
  std::vector<std::string> keys;
  for (const auto& [key, pipeline] : pipelines_) keys.push_back(key);
  return keys;
}

PipelineCache::PipelineCache(VkDevice device, uint32_t max_push_constant_bytes, uint32_t max_storage_buffers)
    : device_(device), max_push_constant_bytes_(max_push_constant_bytes), max_storage_buffers_(max_storage_buffers) {
  VkPipelineCacheCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
  TOHO_VK_CHECK(vkCreatePipelineCache(device_, &info, nullptr, &cache_));
}

PipelineCache::~PipelineCache() {
  for (auto& [key, pipeline] : pipelines_) vkDestroyPipeline(device_, pipeline->pipeline, nullptr);
  for (auto& [key, layout] : layouts_) vkDestroyPipelineLayout(device_, layout, nullptr);
  for (auto& [key, set_layout] : set_layouts_) vkDestroyDescriptorSetLayout(device_, set_layout, nullptr);
  for (auto& [key, module] : modules_) vkDestroyShaderModule(device_, module, nullptr);
  vkDestroyPipelineCache(device_, cache_, nullptr);
}

VkShaderModule PipelineCache::module_for(const kernels::ShaderCode& shader) {
  if (auto it = modules_.find(&shader); it != modules_.end()) return it->second;
  VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  info.codeSize = shader.word_count * sizeof(uint32_t);
  info.pCode = shader.words;
  VkShaderModule module = VK_NULL_HANDLE;
  TOHO_VK_CHECK(vkCreateShaderModule(device_, &info, nullptr, &module));
  modules_.emplace(&shader, module);
  return module;
}

VkDescriptorSetLayout PipelineCache::set_layout_for(uint32_t storage_buffers) {
  if (auto it = set_layouts_.find(storage_buffers); it != set_layouts_.end()) return it->second;
  std::vector<VkDescriptorSetLayoutBinding> bindings(storage_buffers);
  for (uint32_t i = 0; i < storage_buffers; ++i) {
    bindings[i] = {i, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  }
  VkDescriptorSetLayoutCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  info.bindingCount = storage_buffers;
  info.pBindings = bindings.data();
  VkDescriptorSetLayout layout = VK_NULL_HANDLE;
  TOHO_VK_CHECK(vkCreateDescriptorSetLayout(device_, &info, nullptr, &layout));
  set_layouts_.emplace(storage_buffers, layout);
  return layout;
}

VkPipelineLayout PipelineCache::layout_for(KernelInterface interface) {
  const auto key = std::make_pair(interface.storage_buffers, interface.push_constant_bytes);
  if (auto it = layouts_.find(key); it != layouts_.end()) return it->second;
  VkDescriptorSetLayout set_layout = set_layout_for(interface.storage_buffers);
  VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, interface.push_constant_bytes};
  VkPipelineLayoutCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  info.setLayoutCount = 1;
  info.pSetLayouts = &set_layout;
  info.pushConstantRangeCount = interface.push_constant_bytes > 0 ? 1 : 0;
  info.pPushConstantRanges = &push;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  TOHO_VK_CHECK(vkCreatePipelineLayout(device_, &info, nullptr, &layout));
  layouts_.emplace(key, layout);
  return layout;
}

const ComputePipeline& PipelineCache::get(const kernels::ShaderCode& shader, KernelInterface interface,
                                          std::span<const SpecConstant> constants) {
  if (interface.push_constant_bytes > max_push_constant_bytes_) {
    throw Error(std::string("kernel ") + shader.name + " needs " + std::to_string(interface.push_constant_bytes) +
                " bytes of push constants; the device allows " + std::to_string(max_push_constant_bytes_));
  }
  if (interface.storage_buffers > max_storage_buffers_) {
    throw Error(std::string("kernel ") + shader.name + " binds " + std::to_string(interface.storage_buffers) +
                " storage buffers; the device allows " + std::to_string(max_storage_buffers_) + " per shader stage");
  }
  const std::vector<SpecConstant> sorted = sorted_constants(constants);
  const std::string key = key_of(shader, interface, sorted);
  if (auto it = pipelines_.find(key); it != pipelines_.end()) return *it->second;

  std::vector<VkSpecializationMapEntry> entries(sorted.size());
  std::vector<uint32_t> values(sorted.size());
  for (size_t i = 0; i < sorted.size(); ++i) {
    entries[i] = {sorted[i].id, static_cast<uint32_t>(i * sizeof(uint32_t)), sizeof(uint32_t)};
    values[i] = sorted[i].value;
  }
  VkSpecializationInfo specialization{static_cast<uint32_t>(entries.size()), entries.data(),
                                      values.size() * sizeof(uint32_t), values.data()};
  auto pipeline = std::make_unique<ComputePipeline>();
  pipeline->interface = interface;
  pipeline->name = shader.name;
  pipeline->layout = layout_for(interface);
  pipeline->set_layout = set_layout_for(interface.storage_buffers);

  VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = module_for(shader);
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = sorted.empty() ? nullptr : &specialization;
  info.layout = pipeline->layout;
  TOHO_VK_CHECK(vkCreateComputePipelines(device_, cache_, 1, &info, nullptr, &pipeline->pipeline));
  return *pipelines_.emplace(key, std::move(pipeline)).first->second;
}

std::vector<uint8_t> PipelineCache::serialized() const {
  size_t size = 0;
  TOHO_VK_CHECK(vkGetPipelineCacheData(device_, cache_, &size, nullptr));
  std::vector<uint8_t> data(size);
  TOHO_VK_CHECK(vkGetPipelineCacheData(device_, cache_, &size, data.data()));
  data.resize(size);
  return data;
}

}  // namespace toho::engine
