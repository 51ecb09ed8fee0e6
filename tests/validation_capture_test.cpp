// The validation machinery itself: a real API misuse must reach the test's message list.
#include <vulkan/vulkan.h>

#include "engine/device.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

TEST(ValidationCapture, AMisuseProducesAMessage) {
  validation_messages().clear();
  {
    auto context = Context::create(validated_options());
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = 0;  // invalid: VUID-VkBufferCreateInfo-size-00912
    info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    VkBuffer buffer = VK_NULL_HANDLE;
    vkCreateBuffer(engine::device_of(*context).handle(), &info, nullptr, &buffer);
    if (buffer != VK_NULL_HANDLE) vkDestroyBuffer(engine::device_of(*context).handle(), buffer, nullptr);
  }
  ASSERT_FALSE(validation_messages().empty());
  EXPECT_NE(validation_messages().front().find("VkBufferCreateInfo"), std::string::npos) << joined_messages();
  validation_messages().clear();
}

}  // namespace
}  // namespace toho::testing
