// vk::BindingLimits and vk::chunkUnits (engine/vk/binding_limits.h) without a device: the
// device's limits lowered by a cap, and the cutting of a buffer of units into chunks that fit.
#include <gtest/gtest.h>

#include <vector>

#include "engine/error.h"
#include "engine/vk/binding_limits.h"

using namespace bounce;

namespace {

VkPhysicalDeviceLimits deviceLimits() {
  VkPhysicalDeviceLimits l{};
  l.maxStorageBufferRange = 128u << 20;
  l.minStorageBufferOffsetAlignment = 16;
  l.maxTexelBufferElements = 1u << 27;
  l.minTexelBufferOffsetAlignment = 64;
  return l;
}

// Units of the given sizes in bytes, back to back.
std::vector<VkDeviceSize> starts(const std::vector<VkDeviceSize>& sizes) {
  std::vector<VkDeviceSize> s{0};
  for (VkDeviceSize b : sizes) s.push_back(s.back() + b);
  return s;
}

vk::UnitLayout layout(const std::vector<VkDeviceSize>& s, VkDeviceSize element, VkDeviceSize align,
                      VkDeviceSize maxRange) {
  return {[s](uint32_t u) { return s[u]; }, element, align, maxRange};
}

}  // namespace

TEST(BindingLimits, CapLowersEveryRange) {
  const vk::BindingLimits none = vk::bindingLimits(deviceLimits());
  EXPECT_EQ(none.storageRange, 128u << 20);
  EXPECT_EQ(none.texelRange(16), VkDeviceSize(1) << 31);  // 2^27 x 16 bytes, at most 2 GiB
  EXPECT_EQ(none.texelRange(4), VkDeviceSize(1) << 29);
  EXPECT_EQ(none.storageAlignment, 16u);
  EXPECT_EQ(none.texelAlignment, 64u);
  const vk::BindingLimits capped = vk::bindingLimits(deviceLimits(), 16 * 1024);
  EXPECT_EQ(capped.storageRange, 16u * 1024);
  EXPECT_EQ(capped.texelRange(16), 16u * 1024);
  EXPECT_EQ(capped.texelRange(4), 16u * 1024);
  EXPECT_NO_THROW(capped.requireTexelElements(1u << 27, "x"));
  try {
    capped.requireTexelElements((1u << 27) + 1, "radiosity: the vector");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("radiosity: the vector: 134217729 elements exceed the device's texel buffer"),
              std::string::npos)
        << e.what();
  }
}

TEST(BindingLimits, OneChunkWhenEverythingFits) {
  const std::vector<VkDeviceSize> s = starts({64, 128, 0, 64});
  const std::vector<vk::UnitChunk> c = vk::chunkUnits(4, {layout(s, 16, 16, 1024)}, "rows");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].first, 0u);
  EXPECT_EQ(c[0].count, 4u);
  EXPECT_EQ(c[0].windows[0].offset, 0u);
  EXPECT_EQ(c[0].windows[0].range, 256u);
  EXPECT_EQ(c[0].windows[0].firstElement, 0u);
  EXPECT_TRUE(vk::chunkUnits(0, {layout(s, 16, 16, 1024)}, "rows").empty());
}

TEST(BindingLimits, GreedyChunksWithAlignedWindows) {
  // Units of 48 bytes, elements of 8 bytes, offsets aligned to 32, at most 100 bytes a binding.
  const std::vector<VkDeviceSize> s = starts(std::vector<VkDeviceSize>(7, 48));
  const std::vector<vk::UnitChunk> c = vk::chunkUnits(7, {layout(s, 8, 32, 100)}, "rows");
  // Chunk 0: units 0-1 (0..96); chunk 1 starts at 96 (aligned: 96): units 2-3 (96..192);
  // chunk 2 at 192: units 4-5 (192..288); chunk 3 at 288: unit 6 (288..336).
  ASSERT_EQ(c.size(), 4u);
  uint32_t covered = 0;
  for (const vk::UnitChunk& k : c) {
    EXPECT_EQ(k.first, covered);
    covered += k.count;
    const vk::BindingWindow& w = k.windows[0];
    EXPECT_EQ(w.offset % 32, 0u);
    EXPECT_LE(w.offset, s[k.first]);                  // the window holds the chunk's units
    EXPECT_GE(w.offset + w.range, s[k.first + k.count]);
    EXPECT_LE(w.range, 100u);
    EXPECT_EQ(w.firstElement, w.offset / 8);
  }
  EXPECT_EQ(covered, 7u);
  // Units of 40 bytes with offsets aligned to 64: a window may start before its first unit.
  const std::vector<VkDeviceSize> t = starts(std::vector<VkDeviceSize>(6, 40));
  for (const vk::UnitChunk& k : vk::chunkUnits(6, {layout(t, 8, 64, 100)}, "rows")) {
    const vk::BindingWindow& w = k.windows[0];
    EXPECT_EQ(w.offset, t[k.first] / 64 * 64);
    EXPECT_GE(w.offset + w.range, t[k.first + k.count]);
    EXPECT_LE(w.range, 100u);
  }
}

TEST(BindingLimits, EveryLayoutMustFit) {
  // Two buffers over the same units: the second's units are larger, so it decides the chunks.
  const std::vector<VkDeviceSize> small = starts({16, 16, 16, 16}), large = starts({64, 64, 64, 64});
  const std::vector<vk::UnitChunk> c =
      vk::chunkUnits(4, {layout(small, 4, 16, 1024), layout(large, 8, 16, 128)}, "rows");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].count, 2u);
  EXPECT_EQ(c[1].first, 2u);
  ASSERT_EQ(c[1].windows.size(), 2u);
  EXPECT_EQ(c[1].windows[0].offset, 32u);
  EXPECT_EQ(c[1].windows[0].firstElement, 8u);
  EXPECT_EQ(c[1].windows[1].offset, 128u);
  EXPECT_EQ(c[1].windows[1].firstElement, 16u);
}

TEST(BindingLimits, EmptyUnitsBindOneElementAndOversizedUnitsAreNamed) {
  const std::vector<VkDeviceSize> empty = starts({0, 0});
  const std::vector<vk::UnitChunk> c = vk::chunkUnits(2, {layout(empty, 8, 16, 64)}, "rows");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].windows[0].range, 8u);  // a descriptor never binds 0 bytes
  const std::vector<VkDeviceSize> big = starts({32, 200, 32});
  try {
    vk::chunkUnits(3, {layout(big, 8, 16, 128)}, "radiosity: a row of the form factors");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "radiosity: a row of the form factors: one unit (200 bytes) exceeds the device's binding "
                           "size (128)");
  }
}
