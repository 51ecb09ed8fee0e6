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

TEST(HostBufferPool, FreesTheOldestPastItsCap) {
  HostBufferPool pool(1000);
  auto a = pool.take(200);  // 800 bytes
  auto b = pool.take(100);  // 400 bytes
  float* kept = b.get();
  pool.give(std::move(a), 200);
  EXPECT_EQ(pool.cached_bytes(), 800u);
  pool.give(std::move(b), 100);  // 1200 > 1000: the older one goes
  EXPECT_EQ(pool.cached_bytes(), 400u);
  EXPECT_EQ(pool.take(100).get(), kept);
  EXPECT_EQ(pool.cached_bytes(), 0u);
}

TEST(HostBufferPool, HoldsNoMoreThanItsUsersHeldAtOnce) {
  // Buffers of sizes that never come back (chunks of varied requests) must not pile up.
  HostBufferPool pool(1 << 30);
  for (size_t size = 100; size < 200; ++size) pool.give(pool.take(size), size);
  EXPECT_LE(pool.cached_bytes(), 199u * sizeof(float));
  auto big = pool.take(1000);  // 4000 bytes live at once: the cap grows to it
  pool.give(std::move(big), 1000);
  EXPECT_EQ(pool.cached_bytes(), 4000u);
  pool.give(std::unique_ptr<float[]>(new float[2000]()), 2000);  // more than was ever live: freed
  EXPECT_EQ(pool.cached_bytes(), 4000u);
}

}  // namespace
}  // namespace toho::runtime
