#include "framegraph/pool.h"

#include <cassert>

namespace bounce::fg {
namespace {

void check(VkResult r, const char* what) {
  if (r < 0)
    throw GraphError(std::string("frame graph: resource pool: ") + what + " failed (VkResult " +
                     std::to_string(int(r)) + ")");
}

}  // namespace

ResourcePool::ResourcePool(VkDevice device, VkPhysicalDevice physicalDevice,
                           uint32_t keepFrames)
    : device_(device), keepFrames_(keepFrames) {
  vkGetPhysicalDeviceMemoryProperties(physicalDevice, &memory_);
}

ResourcePool::~ResourcePool() {
  for (Item* item : items_) {
    destroy(*item);
    delete item;
  }
}

void ResourcePool::beginFrame() {
  ++frame_;
  // History copies are never freed here: their contents are the point.
  std::erase_if(items_, [&](Item* item) {
    if (item->key.store != 0 || frame_ - item->lastFrame <= keepFrames_) return false;
    destroy(*item);
    delete item;
    return true;
  });
}

ResourcePool::Item& ResourcePool::find(const Key& key, bool history) {
  for (Item* item : items_) {
    if (!(item->key == key)) continue;
    if (!history && item->lastFrame == frame_) continue;  // already handed out this frame
    item->lastFrame = frame_;
    return *item;
  }
  if (history) {
    // A changed description or usage: the old copy becomes an ordinary pooled object and
    // is freed after keepFrames (a frame in flight may still use it).
    for (Item* item : items_)
      if (item->key.store == key.store && item->key.entry == key.entry &&
          item->key.slot == key.slot)
        item->key.store = 0;
  }
  Item* item = new Item{key, {}, {}, frame_};
  try {
    create(*item);
  } catch (...) {
    destroy(*item);
    delete item;
    throw;
  }
  items_.push_back(item);
  ++created_;
  return *item;
}

const PooledBuffer& ResourcePool::acquire(const BufferDesc& desc, VkBufferUsageFlags usage) {
  return find({false, desc, {}, usage}, false).buffer;
}
const PooledImage& ResourcePool::acquire(const ImageDesc& desc, VkImageUsageFlags usage) {
  return find({true, {}, desc, usage}, false).image;
}
const PooledBuffer& ResourcePool::history(uint64_t store, uint32_t entry, uint32_t slot,
                                          const BufferDesc& desc, VkBufferUsageFlags usage) {
  return find({false, desc, {}, usage, store, entry, slot}, true).buffer;
}
const PooledImage& ResourcePool::history(uint64_t store, uint32_t entry, uint32_t slot,
                                         const ImageDesc& desc, VkImageUsageFlags usage) {
  return find({true, {}, desc, usage, store, entry, slot}, true).image;
}

size_t ResourcePool::bufferCount() const {
  size_t n = 0;
  for (const Item* item : items_) n += !item->key.isImage;
  return n;
}
size_t ResourcePool::imageCount() const { return items_.size() - bufferCount(); }

VkDeviceMemory ResourcePool::allocate(const VkMemoryRequirements& req) {
  uint32_t type = kNone;
  for (uint32_t i = 0; i < memory_.memoryTypeCount && type == kNone; ++i)
    if ((req.memoryTypeBits & (1u << i)) &&
        (memory_.memoryTypes[i].propertyFlags & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT))
      type = i;
  for (uint32_t i = 0; i < memory_.memoryTypeCount && type == kNone; ++i)
    if (req.memoryTypeBits & (1u << i)) type = i;
  if (type == kNone) throw GraphError("frame graph: resource pool: no memory type fits");
  VkMemoryAllocateInfo info{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  info.allocationSize = req.size;
  info.memoryTypeIndex = type;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  check(vkAllocateMemory(device_, &info, nullptr, &memory), "vkAllocateMemory");
  return memory;
}

void ResourcePool::create(Item& item) {
  const Key& k = item.key;
  if (!k.isImage) {
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = k.buffer.size;
    info.usage = k.usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(vkCreateBuffer(device_, &info, nullptr, &item.buffer.buffer), "vkCreateBuffer");
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device_, item.buffer.buffer, &req);
    item.buffer.memory = allocate(req);
    check(vkBindBufferMemory(device_, item.buffer.buffer, item.buffer.memory, 0),
          "vkBindBufferMemory");
    return;
  }
  const ImageDesc& d = k.image;
  VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  info.flags = d.cube ? VK_IMAGE_CREATE_CUBE_COMPATIBLE_BIT : 0;
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = d.format;
  info.extent = {d.extent.width, d.extent.height, 1};
  info.mipLevels = d.mips;
  info.arrayLayers = d.layers;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = k.usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  check(vkCreateImage(device_, &info, nullptr, &item.image.image), "vkCreateImage");
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device_, item.image.image, &req);
  item.image.memory = allocate(req);
  check(vkBindImageMemory(device_, item.image.image, item.image.memory, 0), "vkBindImageMemory");

  // Views exist only for usages that take one (a transfer-only image may not have one);
  // they sample or attach the depth aspect of depth/stencil formats.
  const VkImageUsageFlags viewUsage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_STORAGE_BIT |
                                      VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT |
                                      VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT;
  if (!(k.usage & viewUsage)) return;
  VkImageAspectFlags aspect = aspectOfFormat(d.format);
  if (aspect & VK_IMAGE_ASPECT_DEPTH_BIT) aspect = VK_IMAGE_ASPECT_DEPTH_BIT;
  VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  view.image = item.image.image;
  view.format = d.format;
  view.viewType = d.cube ? (d.layers > 6 ? VK_IMAGE_VIEW_TYPE_CUBE_ARRAY : VK_IMAGE_VIEW_TYPE_CUBE)
                  : d.layers > 1 ? VK_IMAGE_VIEW_TYPE_2D_ARRAY
                                 : VK_IMAGE_VIEW_TYPE_2D;
  view.subresourceRange = {aspect, 0, d.mips, 0, d.layers};
  check(vkCreateImageView(device_, &view, nullptr, &item.image.view), "vkCreateImageView");
  if (d.layers > 1)
    for (uint32_t layer = 0; layer < d.layers; ++layer) {
      view.viewType = VK_IMAGE_VIEW_TYPE_2D;
      view.subresourceRange = {aspect, 0, d.mips, layer, 1};
      VkImageView v = VK_NULL_HANDLE;
      check(vkCreateImageView(device_, &view, nullptr, &v), "vkCreateImageView (layer)");
      item.image.layerViews.push_back(v);
    }
}

void ResourcePool::destroy(Item& item) {
  for (VkImageView v : item.image.layerViews) vkDestroyImageView(device_, v, nullptr);
  if (item.image.view) vkDestroyImageView(device_, item.image.view, nullptr);
  if (item.image.image) vkDestroyImage(device_, item.image.image, nullptr);
  if (item.image.memory) vkFreeMemory(device_, item.image.memory, nullptr);
  if (item.buffer.buffer) vkDestroyBuffer(device_, item.buffer.buffer, nullptr);
  if (item.buffer.memory) vkFreeMemory(device_, item.buffer.memory, nullptr);
  item.image = {};
  item.buffer = {};
}

}  // namespace bounce::fg
