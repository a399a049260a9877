#include "engine/vk/resources.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include "engine/vk/check.h"
#include "engine/vk/context.h"

namespace bounce::vk {

VkImageAspectFlags aspectOf(VkFormat format) {
  switch (format) {
    case VK_FORMAT_D16_UNORM:
    case VK_FORMAT_D32_SFLOAT:
    case VK_FORMAT_X8_D24_UNORM_PACK32:
      return VK_IMAGE_ASPECT_DEPTH_BIT;
    case VK_FORMAT_D24_UNORM_S8_UINT:
    case VK_FORMAT_D32_SFLOAT_S8_UINT:
      return VK_IMAGE_ASPECT_DEPTH_BIT | VK_IMAGE_ASPECT_STENCIL_BIT;
    default:
      return VK_IMAGE_ASPECT_COLOR_BIT;
  }
}

// ---------------------------------------------------------------- Buffer

Buffer::Buffer(const Context& c, VkDeviceSize bytes, VkBufferUsageFlags usage, MemoryUse use,
               const char* name)
    : ctx(&c), size(bytes) {
  if (bytes == 0) throw Error(std::string("buffer '") + (name ? name : "?") + "' of size 0");
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = bytes;
  ci.usage = usage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  BOUNCE_VK(vkCreateBuffer(c.device(), &ci, nullptr, &buffer));
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(c.device(), buffer, &req);
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  if (use == MemoryUse::HostVisible) {
    ai.memoryTypeIndex = c.findMemoryType(req.memoryTypeBits, host);
  } else {
    ai.memoryTypeIndex = c.findMemoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  }
  VkResult r = vkAllocateMemory(c.device(), &ai, nullptr, &memory);
  if (r != VK_SUCCESS) {
    vkDestroyBuffer(c.device(), buffer, nullptr);
    buffer = VK_NULL_HANDLE;
    throw Error(std::string("out of GPU memory allocating buffer '") + (name ? name : "?") + "' (" +
                std::to_string(bytes) + " bytes): " + resultName(r));
  }
  BOUNCE_VK(vkBindBufferMemory(c.device(), buffer, memory, 0));
  if (use == MemoryUse::HostVisible) BOUNCE_VK(vkMapMemory(c.device(), memory, 0, VK_WHOLE_SIZE, 0, &mapped));
  c.setName(VK_OBJECT_TYPE_BUFFER, uint64_t(buffer), name);
}

Buffer::~Buffer() {
  if (!ctx) return;
  if (buffer) vkDestroyBuffer(ctx->device(), buffer, nullptr);
  if (memory) vkFreeMemory(ctx->device(), memory, nullptr);
}

Buffer::Buffer(Buffer&& o) noexcept { *this = std::move(o); }

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    this->~Buffer();
    ctx = std::exchange(o.ctx, nullptr);
    buffer = std::exchange(o.buffer, VK_NULL_HANDLE);
    memory = std::exchange(o.memory, VK_NULL_HANDLE);
    size = std::exchange(o.size, 0);
    mapped = std::exchange(o.mapped, nullptr);
  }
  return *this;
}

BufferView::BufferView(const Context& c, VkBuffer buffer, VkFormat format, VkDeviceSize offset, VkDeviceSize range)
    : ctx(&c) {
  VkBufferViewCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  ci.buffer = buffer;
  ci.format = format;
  ci.offset = offset;
  ci.range = range;
  if (vkCreateBufferView(c.device(), &ci, nullptr, &view) != VK_SUCCESS)
    throw Error("cannot create a texel buffer view of " + std::to_string(range) + " bytes at " + std::to_string(offset));
}

BufferView::~BufferView() {
  if (ctx && view) vkDestroyBufferView(ctx->device(), view, nullptr);
}

BufferView::BufferView(BufferView&& o) noexcept { *this = std::move(o); }

BufferView& BufferView::operator=(BufferView&& o) noexcept {
  if (this != &o) {
    this->~BufferView();
    ctx = std::exchange(o.ctx, nullptr);
    view = std::exchange(o.view, VK_NULL_HANDLE);
  }
  return *this;
}

void Buffer::upload(const void* data, VkDeviceSize bytes, VkDeviceSize offset) {
  if (bytes == 0) return;
  if (offset + bytes > size) throw Error("buffer upload out of range");
  if (mapped) {
    std::memcpy(static_cast<char*>(mapped) + offset, data, bytes);
    return;
  }
  Buffer staging(*ctx, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::HostVisible, "staging");
  std::memcpy(staging.mapped, data, bytes);
  ctx->submitAndWait([&](VkCommandBuffer cmd) {
    VkBufferCopy region{0, offset, bytes};
    vkCmdCopyBuffer(cmd, staging.buffer, buffer, 1, &region);
  });
}

void Buffer::download(void* data, VkDeviceSize bytes, VkDeviceSize offset) const {
  if (bytes == 0) return;
  if (offset + bytes > size) throw Error("buffer download out of range");
  if (mapped) {
    std::memcpy(data, static_cast<const char*>(mapped) + offset, bytes);
    return;
  }
  Buffer staging(*ctx, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::HostVisible, "readback");
  ctx->submitAndWait([&](VkCommandBuffer cmd) {
    VkBufferCopy region{offset, 0, bytes};
    vkCmdCopyBuffer(cmd, buffer, staging.buffer, 1, &region);
  });
  std::memcpy(data, staging.mapped, bytes);
}

// ---------------------------------------------------------------- Image

Image::Image(const Context& c, VkFormat fmt, VkExtent2D ext, VkImageUsageFlags usage, uint32_t mipCount,
             uint32_t layerCount, bool cube, const char* name)
    : ctx(&c), format(fmt), extent(ext), layers(layerCount), mips(mipCount) {
  if (ext.width == 0 || ext.height == 0)
    throw Error(std::string("image '") + (name ? name : "?") + "' has zero size");
  VkImageCreateInfo ci{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ci.flags = cube ? VK_IMAGE_CREATE_CUBE_COMPATIBLE_BIT : 0;
  ci.imageType = VK_IMAGE_TYPE_2D;
  ci.format = fmt;
  ci.extent = {ext.width, ext.height, 1};
  ci.mipLevels = mipCount;
  ci.arrayLayers = layerCount;
  ci.samples = VK_SAMPLE_COUNT_1_BIT;
  ci.tiling = VK_IMAGE_TILING_OPTIMAL;
  ci.usage = usage;
  ci.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  BOUNCE_VK(vkCreateImage(c.device(), &ci, nullptr, &image));
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(c.device(), image, &req);
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = c.findMemoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  VkResult r = vkAllocateMemory(c.device(), &ai, nullptr, &memory);
  if (r != VK_SUCCESS) {
    vkDestroyImage(c.device(), image, nullptr);
    image = VK_NULL_HANDLE;
    throw Error(std::string("out of GPU memory allocating image '") + (name ? name : "?") + "' (" +
                std::to_string(ext.width) + "x" + std::to_string(ext.height) + "): " + resultName(r));
  }
  BOUNCE_VK(vkBindImageMemory(c.device(), image, memory, 0));
  VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vi.image = image;
  // More than one cube's layers: a cube array view (a CUBE view must have exactly 6 layers).
  vi.viewType = cube ? (layerCount > 6 ? VK_IMAGE_VIEW_TYPE_CUBE_ARRAY : VK_IMAGE_VIEW_TYPE_CUBE)
                     : (layerCount > 1 ? VK_IMAGE_VIEW_TYPE_2D_ARRAY : VK_IMAGE_VIEW_TYPE_2D);
  vi.format = fmt;
  vi.subresourceRange = {aspectOf(fmt), 0, mipCount, 0, layerCount};
  BOUNCE_VK(vkCreateImageView(c.device(), &vi, nullptr, &view));
  c.setName(VK_OBJECT_TYPE_IMAGE, uint64_t(image), name);
}

Image::~Image() {
  if (!ctx) return;
  if (view) vkDestroyImageView(ctx->device(), view, nullptr);
  if (image) vkDestroyImage(ctx->device(), image, nullptr);
  if (memory) vkFreeMemory(ctx->device(), memory, nullptr);
}

Image::Image(Image&& o) noexcept { *this = std::move(o); }

Image& Image::operator=(Image&& o) noexcept {
  if (this != &o) {
    this->~Image();
    ctx = std::exchange(o.ctx, nullptr);
    image = std::exchange(o.image, VK_NULL_HANDLE);
    view = std::exchange(o.view, VK_NULL_HANDLE);
    memory = std::exchange(o.memory, VK_NULL_HANDLE);
    format = o.format;
    extent = o.extent;
    layers = o.layers;
    mips = o.mips;
  }
  return *this;
}

namespace {

void imageBarrier(const Context& ctx, VkCommandBuffer cmd, VkImage image, uint32_t mip, uint32_t mipCount,
                  VkImageLayout from, VkImageLayout to, VkPipelineStageFlags2 srcStage,
                  VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) {
  VkImageMemoryBarrier2 b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
  b.srcStageMask = srcStage;
  b.srcAccessMask = srcAccess;
  b.dstStageMask = dstStage;
  b.dstAccessMask = dstAccess;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, mip, mipCount, 0, 1};
  VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dep.imageMemoryBarrierCount = 1;
  dep.pImageMemoryBarriers = &b;
  ctx.fn().cmdPipelineBarrier2(cmd, &dep);
}

}  // namespace

Image createTexture2D(const Context& ctx, const uint8_t* rgba8, uint32_t width, uint32_t height, VkFormat format,
                      const char* name) {
  const uint32_t mips = 1 + uint32_t(std::floor(std::log2(double(std::max(width, height)))));
  Image img(ctx, format, {width, height},
            VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT, mips, 1,
            false, name);
  const VkDeviceSize bytes = VkDeviceSize(width) * height * 4;
  Buffer staging(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::HostVisible, "texture staging");
  std::memcpy(staging.mapped, rgba8, bytes);
  ctx.submitAndWait([&](VkCommandBuffer cmd) {
    imageBarrier(ctx, cmd, img.image, 0, mips, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                 VK_PIPELINE_STAGE_2_NONE, 0, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                 VK_ACCESS_2_TRANSFER_WRITE_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {width, height, 1};
    vkCmdCopyBufferToImage(cmd, staging.buffer, img.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
    // Box-filtered mip chain by blits: each level reads the one above it.
    int32_t w = int32_t(width), h = int32_t(height);
    for (uint32_t level = 1; level < mips; ++level) {
      imageBarrier(ctx, cmd, img.image, level - 1, 1, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                   VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                   VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_BLIT_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
      const int32_t nw = std::max(1, w / 2), nh = std::max(1, h / 2);
      VkImageBlit blit{};
      blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, level - 1, 0, 1};
      blit.srcOffsets[1] = {w, h, 1};
      blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, level, 0, 1};
      blit.dstOffsets[1] = {nw, nh, 1};
      vkCmdBlitImage(cmd, img.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, img.image,
                     VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_LINEAR);
      w = nw;
      h = nh;
    }
    if (mips > 1)
      imageBarrier(ctx, cmd, img.image, 0, mips - 1, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                   VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_BLIT_BIT,
                   VK_ACCESS_2_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                   VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    imageBarrier(ctx, cmd, img.image, mips - 1, 1, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                 VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                 VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                 VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
  });
  return img;
}

VkSampler createSampler(const Context& ctx, VkFilter filter, VkSamplerAddressMode mode, bool compareDepth,
                        float maxLod) {
  VkSamplerCreateInfo ci{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  ci.magFilter = ci.minFilter = filter;
  ci.mipmapMode = filter == VK_FILTER_LINEAR ? VK_SAMPLER_MIPMAP_MODE_LINEAR : VK_SAMPLER_MIPMAP_MODE_NEAREST;
  ci.addressModeU = ci.addressModeV = ci.addressModeW = mode;
  ci.maxLod = maxLod;
  ci.borderColor = VK_BORDER_COLOR_FLOAT_OPAQUE_WHITE;
  if (compareDepth) {
    ci.compareEnable = VK_TRUE;
    ci.compareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
  }
  VkSampler s;
  BOUNCE_VK(vkCreateSampler(ctx.device(), &ci, nullptr, &s));
  return s;
}

}  // namespace bounce::vk
