#pragma once
// Vulkan tests run with the Khronos validation layer (and synchronization validation) on.
// Every message the layer sends is collected, and a test that leaves any message fails.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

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

// A fresh validated Context per test; TearDown fails the test on any validation message.
class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    validation_messages().clear();
    context_ = Context::create(validated_options());
  }
  void TearDown() override {
    context_.reset();  // destruction is validated too (leaked objects are reported)
    EXPECT_TRUE(validation_messages().empty()) << joined_messages();
  }
  Context& context() { return *context_; }

  std::unique_ptr<Context> context_;
};

}  // namespace toho::testing
