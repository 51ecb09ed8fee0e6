#pragma once
#include <vulkan/vulkan.h>

#include "toho/device_caps.hpp"

namespace toho::engine {

// Reads the capability record of a physical device. Feature flags (fp16, int8) say what the
// device supports; a Context that wraps a host's device clears them, since it cannot know
// what the host enabled.
DeviceCaps query_device_caps(VkPhysicalDevice physical_device);

}  // namespace toho::engine
