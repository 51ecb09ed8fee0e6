#include <gtest/gtest.h>

#include "toho/context.hpp"
#include "toho/error.hpp"

namespace toho {
namespace {

DeviceCaps device(const char* name, DeviceType type, uint32_t api = VK_API_VERSION_1_3) {
  DeviceCaps caps;
  caps.name = name;
  caps.type = type;
  caps.api_version = api;
  return caps;
}

TEST(DeviceSelection, PrefersDiscreteThenIntegratedThenCpu) {
  const std::vector<DeviceCaps> devices = {device("llvmpipe", DeviceType::cpu),
                                           device("Intel UHD", DeviceType::integrated_gpu),
                                           device("NVIDIA H100", DeviceType::discrete_gpu)};
  EXPECT_EQ(select_device(devices, ""), 2u);
  EXPECT_EQ(select_device({devices[0], devices[1]}, ""), 1u);
  EXPECT_EQ(select_device({devices[0]}, ""), 0u);
}

TEST(DeviceSelection, SkipsDevicesBelowVulkan12) {
  const std::vector<DeviceCaps> devices = {device("old gpu", DeviceType::discrete_gpu, VK_API_VERSION_1_1),
                                           device("llvmpipe", DeviceType::cpu)};
  EXPECT_EQ(select_device(devices, ""), 1u);
  EXPECT_THROW(select_device({devices[0]}, ""), Error);
}

TEST(DeviceSelection, SelectorByIndexOrNameSubstring) {
  const std::vector<DeviceCaps> devices = {device("llvmpipe (LLVM 15)", DeviceType::cpu),
                                           device("NVIDIA H100", DeviceType::discrete_gpu)};
  EXPECT_EQ(select_device(devices, "0"), 0u);
  EXPECT_EQ(select_device(devices, "LLVMPIPE"), 0u);
  EXPECT_EQ(select_device(devices, "h100"), 1u);
}

TEST(DeviceSelection, BadSelectorNamesItselfAndTheDevices) {
  const std::vector<DeviceCaps> devices = {device("llvmpipe", DeviceType::cpu)};
  try {
    select_device(devices, "radeon");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"radeon\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0: llvmpipe"), std::string::npos) << e.what();
  }
  EXPECT_THROW(select_device(devices, "3"), Error);
  EXPECT_THROW(select_device(devices, "99999999999999999999"), Error);
  EXPECT_THROW(select_device({}, ""), Error);
}

}  // namespace
}  // namespace toho
