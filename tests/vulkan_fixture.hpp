#pragma once
// Vulkan tests run with the Khronos validation layer (and synchronization validation) on.
// Every message the layer sends is collected, and a test that leaves any message fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "engine/device.hpp"
#include "runtime/backends/vulkan/pipeline_catalog.hpp"
#include "toho/toho.hpp"

namespace toho::testing {

inline std::vector<std::string>& validation_messages() {
  static std::vector<std::string> messages;
  return messages;
}

inline ContextOptions validated_options() {
  ContextOptions options;
  options.validation = true;
  options.on_validation_message = [](const std::string& message) { validation_messages().push_back(message); };
  return options;
}

inline std::string joined_messages() {
  std::string all;
  for (const auto& m : validation_messages()) all += m + "\n";
  return all;
}

// Every pipeline the test created is one runtime::vulkan_backend_pipelines lists (what
// bench/pipeline_compile_bench compiles cold), so that a new variant cannot miss the list.
inline void expect_pipelines_catalogued(Context& context) {
  engine::Device& device = engine::device_of(context);
  std::vector<std::string> listed;
  for (const auto& entry : runtime::vulkan_backend_pipelines(device.caps())) listed.push_back(entry.key());
  for (const std::string& key : device.pipelines().keys()) {
    EXPECT_NE(std::find(listed.begin(), listed.end(), key), listed.end())
        << "pipeline " << key
        << " is not in runtime::vulkan_backend_pipelines (runtime/backends/vulkan/pipeline_catalog.cpp)";
  }
}

// A fresh validated Context per test; TearDown fails the test on any validation message and on
// a pipeline the catalog does not list.
class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    validation_messages().clear();
    context_ = Context::create(validated_options());
  }
  void TearDown() override {
    if (context_) expect_pipelines_catalogued(*context_);
    context_.reset();  // destruction is validated too (leaked objects are reported)
    EXPECT_TRUE(validation_messages().empty()) << joined_messages();
  }
  Context& context() { return *context_; }

  std::unique_ptr<Context> context_;
};

}  // namespace toho::testing
