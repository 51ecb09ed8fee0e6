// Which device a Context uses: the TOHO_DEVICE / ContextOptions selector, else the best one.
#include <algorithm>
#include <cctype>
#include <string>

#include "toho/context.hpp"
#include "toho/error.hpp"

namespace toho {
namespace {

int preference(const DeviceCaps& caps) {
  if (caps.api_version < VK_API_VERSION_1_2) return -1;  // toho needs Vulkan 1.2
  switch (caps.type) {
    case DeviceType::discrete_gpu:
      return 4;
    case DeviceType::integrated_gpu:
      return 3;
    case DeviceType::virtual_gpu:
      return 2;
    case DeviceType::cpu:
      return 1;
    case DeviceType::other:
      break;
  }
  return 0;
}

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

std::string device_list(const std::vector<DeviceCaps>& devices) {
  std::string list;
  for (size_t i = 0; i < devices.size(); ++i) {
    list += (i ? ", " : "") + std::to_string(i) + ": " + devices[i].name;
  }
  return list.empty() ? "none" : list;
}

}  // namespace

size_t select_device(const std::vector<DeviceCaps>& devices, const std::string& selector) {
  if (devices.empty()) {
    throw Error("no Vulkan device found (install mesa-vulkan-drivers for the lavapipe CPU device)");
  }
  if (selector.empty()) {
    size_t best = 0;
    for (size_t i = 1; i < devices.size(); ++i) {
      if (preference(devices[i]) > preference(devices[best])) best = i;
    }
    if (preference(devices[best]) < 0) {
      throw Error("no Vulkan device supports Vulkan 1.2 (devices: " + device_list(devices) + ")");
    }
    return best;
  }
  if (std::all_of(selector.begin(), selector.end(), [](unsigned char c) { return std::isdigit(c); })) {
    const unsigned long index = selector.size() > 9 ? devices.size() : std::stoul(selector);
    if (index >= devices.size()) {
      throw Error("device index " + selector + " is out of range (devices: " + device_list(devices) + ")");
    }
    return index;
  }
  const std::string needle = lower(selector);
  for (size_t i = 0; i < devices.size(); ++i) {
    if (lower(devices[i].name).find(needle) != std::string::npos) return i;
  }
  throw Error("no Vulkan device name contains \"" + selector + "\" (devices: " + device_list(devices) + ")");
}

}  // namespace toho
