#pragma once
// What one descriptor may bind on a device, and the cutting of large buffers into chunks
// that fit: the one owner of maxStorageBufferRange, maxTexelBufferElements and the offset
// alignments for every pass that binds a buffer too large for one descriptor (the GI
// matrices, sparse rows and alias tables). A cap lowers every limit, so tests can run the
// chunked paths on small scenes.
//
// A chunk is a run of consecutive units (rows, block rows, groups of rows) that one dispatch
// covers. Each buffer the dispatch binds is described by where its units start; a chunk
// holds, per buffer, the window to bind: its offset aligned down to what the device requires
// and the element the shader must subtract from its indices (firstElement).
#include <vulkan/vulkan.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace bounce::vk {

class Context;

struct BindingLimits {
  VkDeviceSize storageRange = 0;      // one storage-buffer binding (bytes)
  VkDeviceSize storageAlignment = 1;  // of a storage binding's offset
  uint64_t texelElements = 0;         // elements of one texel-buffer view
  VkDeviceSize texelAlignment = 1;    // of a texel view's offset
  VkDeviceSize cap = 0;               // the caller's cap on any binding (0: none)

  // Bytes one texel view of elements of `elementBytes` may span.
  VkDeviceSize texelRange(VkDeviceSize elementBytes) const;
  // Throws bounce::Error "<what>: N elements exceed the device's texel buffer size (M)"
  // unless `elements` fit one texel view.
  void requireTexelElements(uint64_t elements, const std::string& what) const;
};

// The device's limits (each range at most 2 GiB, the most one allocation may be on some
// drivers), lowered to `cap` bytes where cap > 0.
BindingLimits bindingLimits(const VkPhysicalDeviceLimits& limits, VkDeviceSize cap = 0);
BindingLimits bindingLimits(const Context& ctx, VkDeviceSize cap = 0);

// One buffer as a sequence of units: unit u spans bytes [start(u), start(u + 1)).
struct UnitLayout {
  std::function<VkDeviceSize(uint32_t)> start;  // defined for 0..units, non-decreasing
  VkDeviceSize elementBytes = 4;  // what the shader indexes; windows start on whole elements
  VkDeviceSize alignment = 1;     // the device's offset alignment (a power of two)
  VkDeviceSize maxRange = 0;      // the most one binding may span
};
// The layouts of the usual bindings under `limits`.
UnitLayout storageLayout(const BindingLimits& limits, VkDeviceSize elementBytes,
                         std::function<VkDeviceSize(uint32_t)> start);
UnitLayout texelLayout(const BindingLimits& limits, VkDeviceSize elementBytes,
                       std::function<VkDeviceSize(uint32_t)> start);

struct BindingWindow {
  VkDeviceSize offset = 0, range = 0;  // to bind (range at least one element)
  uint64_t firstElement = 0;           // offset / elementBytes
};
struct UnitChunk {
  uint32_t first = 0, count = 0;       // units
  std::vector<BindingWindow> windows;  // one per layout, in the order given
};

// Greedy: each chunk takes as many units as fit every layout's maxRange. Throws bounce::Error
// "<what>: one unit (N bytes) exceeds the device's binding size (M)" when a single unit does
// not fit. `units` 0 gives no chunk.
std::vector<UnitChunk> chunkUnits(uint32_t units, const std::vector<UnitLayout>& layouts, const std::string& what);

}  // namespace bounce::vk
