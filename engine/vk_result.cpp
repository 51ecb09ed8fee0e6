#include "engine/vk_result.hpp"

#include <string>

#include "toho/error.hpp"

namespace toho::engine {

const char* vk_result_name(VkResult result) {
  switch (result) {
#define TOHO_RESULT_CASE(r) \
  case r:                   \
    return #r;
    TOHO_RESULT_CASE(VK_SUCCESS)
    TOHO_RESULT_CASE(VK_NOT_READY)
    TOHO_RESULT_CASE(VK_TIMEOUT)
    TOHO_RESULT_CASE(VK_EVENT_SET)
    TOHO_RESULT_CASE(VK_EVENT_RESET)
    TOHO_RESULT_CASE(VK_INCOMPLETE)
    TOHO_RESULT_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    TOHO_RESULT_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    TOHO_RESULT_CASE(VK_ERROR_INITIALIZATION_FAILED)
    TOHO_RESULT_CASE(VK_ERROR_DEVICE_LOST)
    TOHO_RESULT_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    TOHO_RESULT_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    TOHO_RESULT_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    TOHO_RESULT_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    TOHO_RESULT_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    TOHO_RESULT_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    TOHO_RESULT_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    TOHO_RESULT_CASE(VK_ERROR_FRAGMENTED_POOL)
    TOHO_RESULT_CASE(VK_ERROR_UNKNOWN)
    TOHO_RESULT_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
    TOHO_RESULT_CASE(VK_ERROR_INVALID_EXTERNAL_HANDLE)
    TOHO_RESULT_CASE(VK_ERROR_FRAGMENTATION)
    TOHO_RESULT_CASE(VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS)
    TOHO_RESULT_CASE(VK_PIPELINE_COMPILE_REQUIRED)
#undef TOHO_RESULT_CASE
    default:
      return "VkResult(unknown)";
  }
}

void check_vk(VkResult result, std::string_view call) {
  if (result == VK_SUCCESS) return;
  const auto paren = call.find('(');
  const std::string_view function = call.substr(0, paren);
  std::string message = std::string(function) + " failed: " + vk_result_name(result);
  if (result == VK_ERROR_UNKNOWN || static_cast<int>(result) > 0 ||
      std::string_view(vk_result_name(result)) == "VkResult(unknown)") {
    message += " (" + std::to_string(static_cast<int>(result)) + ")";
  }
  throw Error(message);
}

}  // namespace toho::engine
