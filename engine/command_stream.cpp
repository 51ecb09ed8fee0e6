#include "engine/command_stream.hpp"

#include <cstdint>
#include <limits>

#include "engine/device.hpp"
#include "engine/vk_result.hpp"
#include "toho/error.hpp"

namespace toho::engine {
namespace {

constexpr uint32_t kSetsPerPool = 256;
constexpr uint32_t kBuffersPerSet = 16;  // the most any kernel binds (refine_pose: 13)

}  // namespace

CommandStream::CommandStream(Device& device) : device_(device) {
  auto destroy = [&] {
    for (auto& b : batches_) {
      if (b.fence != VK_NULL_HANDLE) vkDestroyFence(device_.handle(), b.fence, nullptr);
      if (b.command_pool != VK_NULL_HANDLE) vkDestroyCommandPool(device_.handle(), b.command_pool, nullptr);
    }
  };
  try {
    for (auto& b : batches_) {
      VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
      pool_info.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
      pool_info.queueFamilyIndex = device_.queue_family();
      TOHO_VK_CHECK(vkCreateCommandPool(device_.handle(), &pool_info, nullptr, &b.command_pool));
      VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
      alloc.commandPool = b.command_pool;
      alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
      alloc.commandBufferCount = 1;
      TOHO_VK_CHECK(vkAllocateCommandBuffers(device_.handle(), &alloc, &b.commands));
      VkFenceCreateInfo fence_info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
      TOHO_VK_CHECK(vkCreateFence(device_.handle(), &fence_info, nullptr, &b.fence));
    }
  } catch (...) {
    destroy();
    throw;
  }
}

CommandStream::~CommandStream() {
  // Work in flight is waited for; work recorded but never submitted is dropped.
  for (auto& b : batches_) {
    if (b.in_flight) vkWaitForFences(device_.handle(), 1, &b.fence, VK_TRUE, std::numeric_limits<uint64_t>::max());
    if (b.recording) vkEndCommandBuffer(b.commands);
    for (auto& action : b.after_completion) action();
    for (auto pool : b.descriptor_pools) vkDestroyDescriptorPool(device_.handle(), pool, nullptr);
    vkDestroyFence(device_.handle(), b.fence, nullptr);
    vkDestroyCommandPool(device_.handle(), b.command_pool, nullptr);
  }
}

void CommandStream::begin_if_needed() {
  Batch& b = current();
  if (b.recording) return;
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  TOHO_VK_CHECK(vkBeginCommandBuffer(b.commands, &begin));
  b.recording = true;
  if (other().in_flight) {
    // The batch before this one may still write what this one reads (or read what it
    // writes): one global dependency on everything submitted earlier covers both.
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                            VK_ACCESS_TRANSFER_WRITE_BIT;
    const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
    vkCmdPipelineBarrier(b.commands, stages, stages, 0, 1, &barrier, 0, nullptr, 0, nullptr);
    ++barriers_;
  }
}

void CommandStream::record_barriers(const BarrierBatch& batch) {
  if (batch.empty()) return;
  vkCmdPipelineBarrier(current().commands, batch.src_stages, batch.dst_stages, 0, 0, nullptr,
                       static_cast<uint32_t>(batch.buffer_barriers.size()), batch.buffer_barriers.data(), 0, nullptr);
  ++barriers_;
}

VkDescriptorSet CommandStream::allocate_descriptor_set(VkDescriptorSetLayout layout) {
  Batch& b = current();
  for (;; ++b.current_pool) {
    if (b.current_pool == b.descriptor_pools.size()) {
      VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSetsPerPool * kBuffersPerSet};
      VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      info.maxSets = kSetsPerPool;
      info.poolSizeCount = 1;
      info.pPoolSizes = &size;
      VkDescriptorPool pool = VK_NULL_HANDLE;
      TOHO_VK_CHECK(vkCreateDescriptorPool(device_.handle(), &info, nullptr, &pool));
      b.descriptor_pools.push_back(pool);
    }
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = b.descriptor_pools[b.current_pool];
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

  Batch& b = current();
  record_barriers(b.hazards.prepare(Stage::compute, uses));
  b.ranges.insert(b.ranges.end(), uses.begin(), uses.end());
  vkCmdBindPipeline(b.commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pipeline);
  vkCmdBindDescriptorSets(b.commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout, 0, 1, &set, 0, nullptr);
  if (!push.empty()) {
    vkCmdPushConstants(b.commands, pipeline.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, static_cast<uint32_t>(push.size()),
                       push.data());
  }
  vkCmdDispatch(b.commands, groups[0], groups[1], groups[2]);
  ++dispatches_;
}

void CommandStream::copy(const BufferSlice& src, const BufferSlice& dst, uint64_t bytes) {
  if (bytes > src.size || bytes > dst.size)
    throw Error("internal: copy of " + std::to_string(bytes) + " bytes past a slice");
  begin_if_needed();
  const BufferUse uses[] = {{src.buffer, src.offset, bytes, false}, {dst.buffer, dst.offset, bytes, true}};
  Batch& b = current();
  record_barriers(b.hazards.prepare(Stage::transfer, uses));
  b.ranges.insert(b.ranges.end(), std::begin(uses), std::end(uses));
  VkBufferCopy region{src.offset, dst.offset, bytes};
  vkCmdCopyBuffer(b.commands, src.buffer, dst.buffer, 1, &region);
}

void CommandStream::keep_alive(std::shared_ptr<const void> object) {
  current().kept_alive.push_back(std::move(object));
}

void CommandStream::after_completion(std::function<void()> action) {
  current().after_completion.push_back(std::move(action));
}

bool CommandStream::recording_touches(const BufferSlice& slice) const {
  return current().hazards.touches({slice.buffer, slice.offset, slice.size, false});
}

bool CommandStream::in_flight_touches(const BufferSlice& slice) const {
  const Batch& b = other();
  if (!b.in_flight) return false;
  for (const BufferUse& use : b.ranges) {
    if (use.buffer == slice.buffer && use.offset < slice.offset + slice.size && slice.offset < use.offset + use.size) {
      return true;
    }
  }
  return false;
}

bool CommandStream::touches(const BufferSlice& slice) const {
  return recording_touches(slice) || in_flight_touches(slice);
}

void CommandStream::submit() {
  Batch& b = current();
  if (!b.recording) {
    // Nothing recorded: what was kept for it (uploads made between submits) can go.
    if (!other().in_flight) recycle(b);
    return;
  }
  wait_in_flight();
  record_barriers(b.hazards.finish_for_host());
  b.recording = false;
  TOHO_VK_CHECK(vkEndCommandBuffer(b.commands));
  device_.submit(b.commands, b.fence);
  b.in_flight = true;
  current_ = 1 - current_;
}

void CommandStream::wait_in_flight() {
  Batch& b = other();
  if (b.in_flight) wait(b);
}

void CommandStream::submit_and_wait() {
  submit();
  wait_in_flight();
  if (!recording()) recycle(current());
}

void CommandStream::wait(Batch& b) {
  const VkResult waited = vkWaitForFences(device_.handle(), 1, &b.fence, VK_TRUE, std::numeric_limits<uint64_t>::max());
  check_vk(waited, "vkWaitForFences");
  TOHO_VK_CHECK(vkResetFences(device_.handle(), 1, &b.fence));
  b.in_flight = false;
  recycle(b);
}

void CommandStream::recycle(Batch& b) {
  TOHO_VK_CHECK(vkResetCommandPool(device_.handle(), b.command_pool, 0));
  for (auto pool : b.descriptor_pools) TOHO_VK_CHECK(vkResetDescriptorPool(device_.handle(), pool, 0));
  b.current_pool = 0;
  b.hazards.reset();
  b.ranges.clear();
  b.kept_alive.clear();
  auto actions = std::move(b.after_completion);
  b.after_completion.clear();
  for (auto& action : actions) action();
}

}  // namespace toho::engine
