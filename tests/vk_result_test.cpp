#include <gtest/gtest.h>

#include "engine/vk_result.hpp"
#include "toho/error.hpp"

namespace toho::engine {
namespace {

TEST(VkResultCheck, SuccessPasses) { EXPECT_NO_THROW(TOHO_VK_CHECK(VK_SUCCESS)); }

TEST(VkResultCheck, FailureNamesTheCallAndTheResult) {
  try {
    check_vk(VK_ERROR_OUT_OF_DEVICE_MEMORY, "vkAllocateMemory(device_, &info, nullptr, &memory)");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "vkAllocateMemory failed: VK_ERROR_OUT_OF_DEVICE_MEMORY");
  }
}

TEST(VkResultCheck, NonSuccessStatusCodesAreErrorsToo) {
  EXPECT_THROW(check_vk(VK_TIMEOUT, "vkWaitForFences(...)"), Error);
  EXPECT_THROW(check_vk(static_cast<VkResult>(-12345), "vkSomething()"), Error);
}

}  // namespace
}  // namespace toho::engine
