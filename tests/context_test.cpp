#include <cstdlib>

#include "engine/device.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

using ContextTest = VulkanTest;

TEST_F(ContextTest, OwnsItsHandlesAndReadsACapabilityRecord) {
  const DeviceCaps& caps = context().caps();
  EXPECT_TRUE(context().owns_handles());
  EXPECT_FALSE(caps.name.empty());
  EXPECT_GE(caps.api_version, VK_API_VERSION_1_2);
  EXPECT_GT(caps.subgroup_size, 0u);
  EXPECT_GE(caps.max_shared_memory_bytes, 16384u);  // the Vulkan minimum
  EXPECT_GE(caps.max_workgroup_invocations, 128u);
  EXPECT_GE(caps.max_push_constants_bytes, 128u);
  EXPECT_FALSE(caps.heaps.empty());
  EXPECT_GT(caps.heaps[0].size_bytes, 0u);
}

TEST_F(ContextTest, LavapipeIsACpuDeviceWithUnifiedMemory) {
  const DeviceCaps& caps = context().caps();
  if (caps.name.find("llvmpipe") == std::string::npos) GTEST_SKIP() << "not lavapipe: " << caps.name;
  EXPECT_TRUE(caps.is_cpu());
  EXPECT_TRUE(caps.unified_memory);
  EXPECT_FALSE(engine::device_of(context()).uses_staging());
}

TEST_F(ContextTest, ListsDevicesAndSelectsByName) {
  const auto devices = list_devices();
  ASSERT_FALSE(devices.empty());
  const size_t picked = select_device(devices, "");
  ContextOptions options = validated_options();
  options.device_selector = devices[picked].name.substr(0, 4);
  auto by_name = Context::create(options);
  EXPECT_EQ(by_name->caps().name.substr(0, 4), devices[picked].name.substr(0, 4));
}

TEST_F(ContextTest, TohoDeviceEnvironmentVariableSelects) {
  ::setenv("TOHO_DEVICE", "no-such-device-anywhere", 1);
  EXPECT_THROW(Context::create(validated_options()), Error);
  ::setenv("TOHO_DEVICE", "0", 1);
  EXPECT_NO_THROW(Context::create(validated_options()));
  ::unsetenv("TOHO_DEVICE");
}

TEST_F(ContextTest, PipelineCacheDataIsAvailable) {
  EXPECT_NO_THROW(run_linear_self_test(context()));
  EXPECT_FALSE(context().pipeline_cache_data().empty());
}

}  // namespace
}  // namespace toho::testing
