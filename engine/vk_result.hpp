#pragma once
// Every VkResult is checked: a failure becomes a toho::Error naming the call and the result.
#include <vulkan/vulkan.h>

#include <string_view>

namespace toho::engine {

const char* vk_result_name(VkResult result);

// Throws toho::Error("<call> failed: <result>") unless result is VK_SUCCESS.
void check_vk(VkResult result, std::string_view call);

}  // namespace toho::engine

// Names the called function (the text before its first parenthesis) in the error.
#define TOHO_VK_CHECK(expr) ::toho::engine::check_vk((expr), #expr)
