#pragma once
// A test run once per backend (cpu, vulkan), with the Vulkan fixture's validation checks and
// host <-> tensor helpers. Instantiate with TOHO_BOTH_BACKENDS(Suite).
#include <memory>
#include <span>
#include <vector>

#include "tests/vulkan_fixture.hpp"

namespace toho::testing {

// Host values into a new tensor of `backend`, and a tensor's values back.
inline Tensor upload_to(Backend& backend, std::span<const float> values) {
  Tensor t = backend.create_tensor(values.size());
  backend.write(t, values);
  return t;
}
inline std::vector<float> download_from(Backend& backend, const Tensor& t) {
  std::vector<float> values(t.size());
  backend.read(t, values);
  return values;
}

class BackendTest : public VulkanTest, public ::testing::WithParamInterface<BackendKind> {
 protected:
  void SetUp() override {
    VulkanTest::SetUp();
    backend_ = GetParam() == BackendKind::cpu ? make_cpu_backend() : make_vulkan_backend(context());
  }
  void TearDown() override {
    backend_.reset();
    VulkanTest::TearDown();
  }
  Tensor upload(std::span<const float> values) { return upload_to(*backend_, values); }
  std::vector<float> download(const Tensor& t) { return download_from(*backend_, t); }
  std::unique_ptr<Backend> backend_;
};

#define TOHO_BOTH_BACKENDS(suite)                                                    \
  INSTANTIATE_TEST_SUITE_P(                                                          \
      BothBackends, suite, ::testing::Values(BackendKind::cpu, BackendKind::vulkan), \
      [](const auto& test_info) { return test_info.param == BackendKind::cpu ? "cpu" : "vulkan"; })

}  // namespace toho::testing
