// Bad linear requests: one clear error naming what is wrong, on both backends.
#include <cmath>
#include <functional>

#include "runtime/backends/vulkan/vulkan_backend.hpp"
#include "tests/expect_error.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

TEST(LinearLayout, RejectsBadParameters) {
  LinearParams p;
  p.rows = 4, p.in_features = 8, p.out_features = 2;
  auto with = [&](auto change) {
    LinearParams q = p;
    change(q);
    return [q] { resolve_linear_layout(q); };
  };
  expect_error_containing(with([](LinearParams& q) { q.batch = 0; }), "batch is 0");
  expect_error_containing(with([](LinearParams& q) { q.in_features = 0; }), "in_features is 0");
  expect_error_containing(with([](LinearParams& q) { q.x_row_stride = 7; }),
                          "x_row_stride 7 is shorter than in_features 8");
  expect_error_containing(with([](LinearParams& q) { q.y_row_stride = 1; }), "y_row_stride 1");
  expect_error_containing(with([](LinearParams& q) { q.activation = static_cast<Activation>(99); }),
                          "activation code 99");
  expect_error_containing(with([](LinearParams& q) { q.residual_scale = std::nanf(""); }), "residual_scale");
  expect_error_containing(with([](LinearParams& q) { q.has_bias = false, q.per_item_bias = true; }), "per_item_bias");
  expect_error_containing(with([](LinearParams& q) { q.batch = 70000, q.rows = 70000; }), "over the 2^32-1 limit");
}

class LinearErrors : public VulkanTest, public ::testing::WithParamInterface<BackendKind> {
 protected:
  std::unique_ptr<Backend> make() {
    return GetParam() == BackendKind::cpu ? make_cpu_backend() : make_vulkan_backend(context());
  }
};

TEST_P(LinearErrors, OperandProblemsAreNamed) {
  auto backend = make();
  auto other = make_cpu_backend();
  LinearParams p;
  p.rows = 4, p.in_features = 8, p.out_features = 2;
  Tensor x = backend->create_tensor(32), w = backend->create_tensor(16), b = backend->create_tensor(2);
  Tensor y = backend->create_tensor(8), small = backend->create_tensor(3), foreign = other->create_tensor(32);
  expect_error_containing([&] { backend->linear(p, {nullptr, &w, &b, nullptr, &y}); }, "operand 'x' is missing");
  expect_error_containing(
      [&] {
        backend->linear(p, {&x, &small, &b, nullptr, &y});
      },
      "operand 'weight' has 3 elements, the layout needs 16");
  expect_error_containing([&] { backend->linear(p, {&x, &w, nullptr, nullptr, &y}); }, "operand 'bias' is missing");
  expect_error_containing([&] { backend->linear(p, {&foreign, &w, &b, nullptr, &y}); }, "was not created by this");
  expect_error_containing([&] { backend->linear(p, {&x, &w, &b, &y, &y}); }, "params.residual is none");
  LinearParams square = p;
  square.in_features = square.out_features = 8;
  Tensor w8 = backend->create_tensor(64);
  expect_error_containing(
      [&] {
        backend->linear(square, {&x, &w8, nullptr, nullptr, &x});
      },
      "operand 'bias' is missing");
  square.has_bias = false;
  expect_error_containing(
      [&] {
        backend->linear(square, {&x, &w8, nullptr, nullptr, &x});
      },
      "y must not be the same tensor as x");
}

TEST_P(LinearErrors, TensorProblemsAreNamed) {
  auto backend = make();
  expect_error_containing([&] { backend->create_tensor(0); }, "0 elements");
  Tensor t = backend->create_tensor(4);
  expect_error_containing([&] { backend->write(t, std::vector<float>(5)); }, "write of 5 elements into a tensor of 4");
  std::vector<float> out(9);
  expect_error_containing([&] { backend->read(t, out); }, "read of 9 elements from a tensor of 4");
  expect_error_containing([&] { backend->read(Tensor(), out); }, "empty tensor handle");
}

INSTANTIATE_TEST_SUITE_P(BothBackends, LinearErrors, ::testing::Values(BackendKind::cpu, BackendKind::vulkan),
                         [](const auto& test_info) { return test_info.param == BackendKind::cpu ? "cpu" : "vulkan"; });

}  // namespace
}  // namespace toho::testing
