#pragma once
// A VkInstance, created here or borrowed from a host application, with the Khronos validation
// layer and a debug messenger when asked for.
#include <vulkan/vulkan.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace toho::engine {

using ValidationSink = std::function<void(const std::string&)>;

class Instance {
 public:
  // Creates an instance for Vulkan 1.2. With `validation`, enables VK_LAYER_KHRONOS_validation
  // with synchronization validation and sends every warning and error to `sink` (stderr when
  // the sink is empty). Throws toho::Error when the layer is asked for but not installed.
  Instance(bool validation, ValidationSink sink);
  // Borrows a host's instance; destroys nothing.
  explicit Instance(VkInstance borrowed);
  ~Instance();
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  VkInstance handle() const { return instance_; }
  std::vector<VkPhysicalDevice> physical_devices() const;

 private:
  VkInstance instance_ = VK_NULL_HANDLE;
  bool owned_ = false;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  // Heap-allocated so that its address, given to the messenger, stays fixed.
  std::unique_ptr<ValidationSink> sink_;
};

// True when TOHO_VALIDATION is set to something other than "0" or "".
bool validation_requested_by_environment();

}  // namespace toho::engine
