#include <gtest/gtest.h>

#include "engine/range_allocator.hpp"
#include "toho/error.hpp"

namespace toho::engine {
namespace {

TEST(RangeAllocator, AlignsEveryAllocation) {
  RangeAllocator ranges(1024);
  const auto a = ranges.allocate(10, 16);
  const auto b = ranges.allocate(10, 64);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, 0u);
  EXPECT_EQ(*b % 64, 0u);
  EXPECT_GE(*b, 10u);
  EXPECT_EQ(ranges.bytes_in_use(), 20u);
}

TEST(RangeAllocator, ReturnsNulloptWhenFull) {
  RangeAllocator ranges(256);
  EXPECT_TRUE(ranges.allocate(256, 16));
  EXPECT_FALSE(ranges.allocate(16, 16));
}

TEST(RangeAllocator, CoalescesNeighboursOnRelease) {
  RangeAllocator ranges(300);
  const auto a = ranges.allocate(100, 1);
  const auto b = ranges.allocate(100, 1);
  const auto c = ranges.allocate(100, 1);
  ASSERT_TRUE(a && b && c);
  EXPECT_FALSE(ranges.allocate(150, 1));
  ranges.release(*a);
  ranges.release(*c);
  EXPECT_FALSE(ranges.allocate(150, 1));  // two free holes of 100, not one of 200
  ranges.release(*b);
  EXPECT_TRUE(ranges.empty());
  const auto whole = ranges.allocate(300, 1);
  ASSERT_TRUE(whole);
  EXPECT_EQ(*whole, 0u);
}

TEST(RangeAllocator, RejectsUnknownOrDoubleRelease) {
  RangeAllocator ranges(128);
  const auto a = ranges.allocate(32, 16);
  ASSERT_TRUE(a);
  EXPECT_THROW(ranges.release(*a + 16), Error);
  ranges.release(*a);
  EXPECT_THROW(ranges.release(*a), Error);
}

TEST(RangeAllocator, RejectsZeroSizeAndBadAlignment) {
  RangeAllocator ranges(128);
  EXPECT_THROW(ranges.allocate(0, 16), Error);
  EXPECT_THROW(ranges.allocate(16, 24), Error);
}

}  // namespace
}  // namespace toho::engine
