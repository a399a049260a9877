#include "engine/vk/binding_limits.h"

#include <algorithm>

#include "engine/error.h"
#include "engine/vk/context.h"

namespace bounce::vk {
namespace {

constexpr VkDeviceSize kMaxRange = VkDeviceSize(1) << 31;

VkDeviceSize capped(VkDeviceSize range, VkDeviceSize cap) {
  range = std::min(range, kMaxRange);
  return cap ? std::min(range, cap) : range;
}

}  // namespace

VkDeviceSize BindingLimits::texelRange(VkDeviceSize elementBytes) const {
  return capped(VkDeviceSize(texelElements) * elementBytes, cap);
}

void BindingLimits::requireTexelElements(uint64_t elements, const std::string& what) const {
  if (elements > texelElements)
    throw Error(what + ": " + std::to_string(elements) + " elements exceed the device's texel buffer size (" +
                std::to_string(texelElements) + ")");
}

BindingLimits bindingLimits(const VkPhysicalDeviceLimits& limits, VkDeviceSize cap) {
  BindingLimits b;
  b.storageRange = capped(limits.maxStorageBufferRange, cap);
  b.storageAlignment = std::max<VkDeviceSize>(limits.minStorageBufferOffsetAlignment, 1);
  b.texelElements = limits.maxTexelBufferElements;
  b.texelAlignment = std::max<VkDeviceSize>(limits.minTexelBufferOffsetAlignment, 1);
  b.cap = cap;
  return b;
}

BindingLimits bindingLimits(const Context& ctx, VkDeviceSize cap) {
  return bindingLimits(ctx.properties().limits, cap);
}

UnitLayout storageLayout(const BindingLimits& limits, VkDeviceSize elementBytes,
                         std::function<VkDeviceSize(uint32_t)> start) {
  return {std::move(start), elementBytes, limits.storageAlignment, limits.storageRange};
}

UnitLayout texelLayout(const BindingLimits& limits, VkDeviceSize elementBytes,
                       std::function<VkDeviceSize(uint32_t)> start) {
  return {std::move(start), elementBytes, limits.texelAlignment, limits.texelRange(elementBytes)};
}

std::vector<UnitChunk> chunkUnits(uint32_t units, const std::vector<UnitLayout>& layouts, const std::string& what) {
  // Offsets align to the device's alignment and to whole elements (both powers of two).
  std::vector<VkDeviceSize> align;
  for (const UnitLayout& l : layouts) align.push_back(std::max(l.alignment, l.elementBytes));
  std::vector<UnitChunk> chunks;
  for (uint32_t first = 0; first < units;) {
    UnitChunk c;
    c.first = first;
    std::vector<VkDeviceSize> offset(layouts.size());
    for (size_t b = 0; b < layouts.size(); ++b) offset[b] = layouts[b].start(first) / align[b] * align[b];
    auto fits = [&](uint32_t end) {  // units [first, end) in every layout's one binding
      for (size_t b = 0; b < layouts.size(); ++b)
        if (layouts[b].start(end) - offset[b] > layouts[b].maxRange) return false;
      return true;
    };
    uint32_t end = first + 1;
    while (end < units && fits(end + 1)) ++end;
    for (size_t b = 0; b < layouts.size(); ++b) {
      const UnitLayout& l = layouts[b];
      BindingWindow w;
      w.offset = offset[b];
      w.range = std::max(l.start(end) - offset[b], l.elementBytes);
      if (w.range > l.maxRange)
        throw Error(what + ": one unit (" + std::to_string(l.start(first + 1) - l.start(first)) +
                    " bytes) exceeds the device's binding size (" + std::to_string(l.maxRange) + ")");
      w.firstElement = offset[b] / l.elementBytes;
      c.windows.push_back(w);
    }
    c.count = end - first;
    chunks.push_back(std::move(c));
    first = end;
  }
  return chunks;
}

}  // namespace bounce::vk
