#include "engine/command_stream.hpp"

#include <cstdint>
#include <limits>

#include "engine/device.hpp"
#include "engine/vk_result.hpp"
#include "toho/error.hpp"

namespace toho::engine {
namespace {

constexpr uint32_t kSetsPerPool = 256;
constexpr uint32_t kBuffersPerSet = 8;

}  // namespace

CommandStream::CommandStream(Device& device) : device_(device) {
  VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool_info.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
  pool_info.queueFamilyIndex = device_.queue_family();
  TOHO_VK_CHECK(vkCreateCommandPool(device_.handle(), &pool_info, nullptr, &command_pool_));
  VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  alloc.commandPool = command_pool_;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VkFenceCreateInfo fence_info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  try {
    TOHO_VK_CHECK(vkAllocateCommandBuffers(device_.handle(), &alloc, &commands_));
    TOHO_VK_CHECK(vkCreateFence(device_.handle(), &fence_info, nullptr, &fence_));
  } catch (...) {
    vkDestroyCommandPool(device_.handle(), command_pool_, nullptr);
    throw;
  }
}

CommandStream::~CommandStream() {
  // Every submit is waited for, so nothing is in flight here; work recorded but never
  // submitted is dropped.
  if (recording_) vkEndCommandBuffer(commands_);
  for (auto& action : after_completion_) action();
  for (auto pool : descriptor_pools_) vkDestroyDescriptorPool(device_.handle(), pool, nullptr);
  vkDestroyFence(device_.handle(), fence_, nullptr);
  vkDestroyCommandPool(device_.handle(), command_pool_, nullptr);
}

void CommandStream::begin_if_needed() {
  if (recording_) return;
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  TOHO_VK_CHECK(vkBeginCommandBuffer(commands_, &begin));
  recording_ = true;
}

void CommandStream::record_barriers(const BarrierBatch& batch) {
  if (batch.empty()) return;
  vkCmdPipelineBarrier(commands_, batch.src_stages, batch.dst_stages, 0, 0, nullptr,
                       static_cast<uint32_t>(batch.buffer_barriers.size()), batch.buffer_barriers.data(), 0, nullptr);
  ++barriers_;
}

VkDescriptorSet CommandStream::allocate_descriptor_set(VkDescriptorSetLayout layout) {
  for (;; ++current_pool_) {
    if (current_pool_ == descriptor_pools_.size()) {
      VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSetsPerPool * kBuffersPerSet};
      VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      info.maxSets = kSetsPerPool;
      info.poolSizeCount = 1;
      info.pPoolSizes = &size;
      VkDescriptorPool pool = VK_NULL_HANDLE;
      TOHO_VK_CHECK(vkCreateDescriptorPool(device_.handle(), &info, nullptr, &pool));
      descriptor_pools_.push_back(pool);
    }
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = descriptor_pools_[current_pool_];
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &layout;
    VkDescriptorSet set = VK_NULL_HANDLE;
    const VkResult result = vkAllocateDescriptorSets(device_.handle(), &alloc, &set);
    if (result == VK_SUCCESS) return set;
    if (result != VK_ERROR_OUT_OF_POOL_MEMORY && result != VK_ERROR_FRAGMENTED_POOL) {
      check_vk(result, "vkAllocateDescriptorSets");
    }
  }
}

void CommandStream::dispatch(const ComputePipeline& pipeline, std::span<const BufferBinding> bindings,
                             std::span<const std::byte> push, std::array<uint32_t, 3> groups) {
  if (bindings.size() != pipeline.interface.storage_buffers || bindings.size() > kBuffersPerSet) {
    throw Error("kernel " + pipeline.name + " takes " + std::to_string(pipeline.interface.storage_buffers) +
                " buffers, " + std::to_string(bindings.size()) + " were bound");
  }
  if (push.size() != pipeline.interface.push_constant_bytes) {
    throw Error("kernel " + pipeline.name + " takes " + std::to_string(pipeline.interface.push_constant_bytes) +
                " bytes of push constants, " + std::to_string(push.size()) + " were given");
  }
  const auto& limits = device_.caps().max_workgroup_count;
  for (int d = 0; d < 3; ++d) {
    if (groups[d] == 0 || groups[d] > limits[d]) {
      throw Error("kernel " + pipeline.name + ": " + std::to_string(groups[d]) + " workgroups along axis " +
                  std::to_string(d) + " (the device allows 1 to " + std::to_string(limits[d]) + ")");
    }
  }
  const uint64_t max_range = device_.caps().max_storage_buffer_range;
  std::vector<BufferUse> uses;
  std::vector<VkDescriptorBufferInfo> infos(bindings.size());
  for (size_t i = 0; i < bindings.size(); ++i) {
    const auto& slice = bindings[i].slice;
    if (slice.size > max_range) {
      throw Error("kernel " + pipeline.name + ": binding " + std::to_string(i) + " is " + std::to_string(slice.size) +
                  " bytes, over the device's maxStorageBufferRange of " + std::to_string(max_range));
    }
    infos[i] = {slice.buffer, slice.offset, slice.size};
    uses.push_back({slice.buffer, slice.offset, slice.size, bindings[i].write});
  }

  begin_if_needed();
  VkDescriptorSet set = allocate_descriptor_set(pipeline.set_layout);
  std::vector<VkWriteDescriptorSet> writes(bindings.size());
  for (size_t i = 0; i < bindings.size(); ++i) {
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = static_cast<uint32_t>(i);
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(device_.handle(), static_cast<uint32_t>(writes.size()), writes.data(), 0, nullptr);

  record_barriers(hazards_.prepare(Stage::compute, uses));
  vkCmdBindPipeline(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pipeline);
  vkCmdBindDescriptorSets(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout, 0, 1, &set, 0, nullptr);
  if (!push.empty()) {
    vkCmdPushConstants(commands_, pipeline.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0,
                       static_cast<uint32_t>(push.size()), push.data());
  }
  vkCmdDispatch(commands_, groups[0], groups[1], groups[2]);
  ++dispatches_;
}

void CommandStream::copy(const BufferSlice& src, const BufferSlice& dst, uint64_t bytes) {
  if (bytes > src.size || bytes > dst.size) throw Error("internal: copy of " + std::to_string(bytes) + " bytes past a slice");
  begin_if_needed();
  const BufferUse uses[] = {{src.buffer, src.offset, bytes, false}, {dst.buffer, dst.offset, bytes, true}};
  record_barriers(hazards_.prepare(Stage::transfer, uses));
  VkBufferCopy region{src.offset, dst.offset, bytes};
  vkCmdCopyBuffer(commands_, src.buffer, dst.buffer, 1, &region);
}

void CommandStream::keep_alive(std::shared_ptr<const void> object) { kept_alive_.push_back(std::move(object)); }

void CommandStream::after_completion(std::function<void()> action) { after_completion_.push_back(std::move(action)); }

bool CommandStream::touches(const BufferSlice& slice) const {
  return hazards_.touches({slice.buffer, slice.offset, slice.size, false});
}

void CommandStream::submit_and_wait() {
  if (!recording_) {
    recycle();
    return;
  }
  record_barriers(hazards_.finish_for_host());
  recording_ = false;
  TOHO_VK_CHECK(vkEndCommandBuffer(commands_));
  device_.submit(commands_, fence_);
  const VkResult waited = vkWaitForFences(device_.handle(), 1, &fence_, VK_TRUE, std::numeric_limits<uint64_t>::max());
  check_vk(waited, "vkWaitForFences");
  TOHO_VK_CHECK(vkResetFences(device_.handle(), 1, &fence_));
  recycle();
}

void CommandStream::recycle() {
  TOHO_VK_CHECK(vkResetCommandPool(device_.handle(), command_pool_, 0));
  for (auto pool : descriptor_pools_) TOHO_VK_CHECK(vkResetDescriptorPool(device_.handle(), pool, 0));
  current_pool_ = 0;
  hazards_.reset();
  kept_alive_.clear();
  auto actions = std::move(after_completion_);
  after_completion_.clear();
  for (auto& action : actions) action();
}

}  // namespace toho::engine
