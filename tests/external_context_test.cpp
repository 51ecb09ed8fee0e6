// A host application (a game engine) owns the instance, device and queue; toho wraps them,
// runs on them and leaves them alive and clean.
#include <vulkan/vulkan.h>

#include <vector>

#include "engine/instance.hpp"
#include "runtime/ops/linear/linear_check.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

struct HostVulkan {
  engine::Instance instance{true, [](const std::string& m) { validation_messages().push_back(m); }};
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  uint32_t family = 0;
  VkQueue queue = VK_NULL_HANDLE;

  HostVulkan() {
    const auto devices = instance.physical_devices();
    physical = devices.at(select_device(list_devices(), ""));
    uint32_t count = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, families.data());
    while (!(families.at(family).queueFlags & VK_QUEUE_COMPUTE_BIT)) ++family;
    const float priority = 1.0f;
    VkDeviceQueueCreateInfo queue_info{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    queue_info.queueFamilyIndex = family;
    queue_info.queueCount = 1;
    queue_info.pQueuePriorities = &priority;
    VkDeviceCreateInfo info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    info.queueCreateInfoCount = 1;
    info.pQueueCreateInfos = &queue_info;
    if (vkCreateDevice(physical, &info, nullptr, &device) != VK_SUCCESS) throw Error("host vkCreateDevice failed");
    vkGetDeviceQueue(device, family, 0, &queue);
  }
  ~HostVulkan() { vkDestroyDevice(device, nullptr); }  // validation reports objects toho leaked

  ExternalHandles handles() const { return {instance.handle(), physical, device, family, queue, VK_API_VERSION_1_2}; }
};

TEST(ExternalContext, RunsOnHostHandlesAndLeavesThemAlive) {
  validation_messages().clear();
  {
    HostVulkan host;
    {
      auto context = Context::wrap(host.handles());
      EXPECT_FALSE(context->owns_handles());
      EXPECT_FALSE(context->caps().fp16_storage);  // unknown what the host enabled
      auto vulkan = make_vulkan_backend(*context);
      auto cpu = make_cpu_backend();
      LinearParams p;
      p.batch = 4, p.rows = 5, p.in_features = 19, p.out_features = 11, p.per_item_weights = true;
      p.activation = Activation::sigmoid;
      const auto inputs = runtime::random_linear_inputs(p, 3);
      EXPECT_LE(runtime::linear_parity_error(p, inputs, runtime::run_linear(*vulkan, p, inputs),
                                             runtime::run_linear(*cpu, p, inputs)),
                1e-5);
      EXPECT_GE(context->submit_count(), 1u);
    }
    // The host's device and queue still work after toho is gone.
    EXPECT_EQ(vkQueueWaitIdle(host.queue), VK_SUCCESS);
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = 256;
    info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    VkBuffer buffer = VK_NULL_HANDLE;
    EXPECT_EQ(vkCreateBuffer(host.device, &info, nullptr, &buffer), VK_SUCCESS);
    vkDestroyBuffer(host.device, buffer, nullptr);
  }
  EXPECT_TRUE(validation_messages().empty()) << joined_messages();
}

TEST(ExternalContext, RejectsMissingOrWrongHandles) {
  HostVulkan host;
  auto handles = host.handles();
  handles.device = VK_NULL_HANDLE;
  EXPECT_THROW(Context::wrap(handles), Error);
  handles = host.handles();
  handles.queue_family_index = 1000;
  try {
    Context::wrap(handles);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("queue_family_index 1000"), std::string::npos) << e.what();
  }
  handles = host.handles();
  handles.instance_api_version = VK_API_VERSION_1_1;
  EXPECT_THROW(Context::wrap(handles), Error);
}

}  // namespace
}  // namespace toho::testing
