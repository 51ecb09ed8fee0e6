#include <gtest/gtest.h>

#include "runtime/backends/cpu/host_buffer_pool.hpp"

namespace toho::runtime {
namespace {

TEST(HostBufferPool, ReusesReleasedBuffersZeroed) {
  HostBufferPool pool(1 << 20);
  auto a = pool.take(100);
  float* address = a.get();
  a[7] = 3.0f;
  pool.give(std::move(a), 100);
  EXPECT_EQ(pool.cached_bytes(), 400u);
  auto b = pool.take(100);
  EXPECT_EQ(b.get(), address);
  EXPECT_EQ(b[7], 0.0f);
  EXPECT_EQ(pool.cached_bytes(), 0u);
  auto c = pool.take(50);  // another size: a new buffer
  EXPECT_NE(c.get(), address);
}

TEST(HostBufferPool, FreesWhatIsOverItsCap) {
  HostBufferPool pool(1000);
  pool.give(std::unique_ptr<float[]>(new float[200]()), 200);  // 800 bytes: kept
  pool.give(std::unique_ptr<float[]>(new float[100]()), 100);  // would make 1200: freed
  EXPECT_EQ(pool.cached_bytes(), 800u);
}

}  // namespace
}  // namespace toho::runtime
