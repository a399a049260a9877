#pragma once
// Physical buffers and images behind the graph's transient and history resources. Persists
// across frames: a rebuilt graph asking for the same (description, usage) gets the same
// object back, so steady-state frames allocate nothing. Objects unused for `keepFrames`
// frames are freed (keep it >= frames in flight). History copies are never freed early.
// Memory: one vkAllocateMemory per object, device-local (lavapipe's one heap is also
// host-visible); bounce's transients are few and large.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <vector>

#include "framegraph/graph.h"

namespace bounce::fg {

struct PooledBuffer {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
};
struct PooledImage {
  VkImage image = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;              // whole image
  std::vector<VkImageView> layerViews;            // one 2D view per layer when layers > 1
  VkDeviceMemory memory = VK_NULL_HANDLE;
};

class ResourcePool {
 public:
  ResourcePool(VkDevice device, VkPhysicalDevice physicalDevice, uint32_t keepFrames = 3);
  ~ResourcePool();
  ResourcePool(const ResourcePool&) = delete;
  ResourcePool& operator=(const ResourcePool&) = delete;

  // Called by Graph::execute: starts a frame, frees objects unused for keepFrames frames.
  void beginFrame();
  uint64_t frame() const { return frame_; }

  // An object not yet handed out this frame with this description and usage.
  const PooledBuffer& acquire(const BufferDesc& desc, VkBufferUsageFlags usage);
  const PooledImage& acquire(const ImageDesc& desc, VkImageUsageFlags usage);
  // The persistent copy `slot` (0/1) of a history entry; recreated if desc/usage changed.
  const PooledBuffer& history(uint64_t store, uint32_t entry, uint32_t slot,
                              const BufferDesc& desc, VkBufferUsageFlags usage);
  const PooledImage& history(uint64_t store, uint32_t entry, uint32_t slot,
                             const ImageDesc& desc, VkImageUsageFlags usage);

  size_t bufferCount() const;  // live objects, history included
  size_t imageCount() const;
  uint64_t created() const { return created_; }  // objects ever created

 private:
  struct Key {
    bool isImage;
    BufferDesc buffer;
    ImageDesc image;
    uint32_t usage;
    uint64_t store = 0;  // history: store id, entry, slot (store 0: transient)
    uint32_t entry = 0, slot = 0;
    bool operator==(const Key&) const = default;
  };
  struct Item {
    Key key;
    PooledBuffer buffer;
    PooledImage image;
    uint64_t lastFrame = 0;
  };
  Item& find(const Key& key, bool history);
  void create(Item& item);
  void destroy(Item& item);
  VkDeviceMemory allocate(const VkMemoryRequirements& req);

  VkDevice device_;
  VkPhysicalDeviceMemoryProperties memory_{};
  uint32_t keepFrames_;
  uint64_t frame_ = 0;
  uint64_t created_ = 0;
  std::vector<Item*> items_;
};

}  // namespace bounce::fg
