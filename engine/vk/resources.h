#pragma once
// Owning wrappers for buffers and images the engine creates outside the frame graph
// (scene geometry, textures, persistent GI data). Memory comes straight from
// vkAllocateMemory: bounce creates few, large, long-lived objects.
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <span>

namespace bounce::vk {

class Context;

enum class MemoryUse { DeviceLocal, HostVisible };

struct Buffer {
  const Context* ctx = nullptr;
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  void* mapped = nullptr;  // persistently mapped when host visible

  Buffer() = default;
  Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use,
         const char* name = nullptr);
  ~Buffer();
  Buffer(Buffer&& o) noexcept;
  Buffer& operator=(Buffer&& o) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  explicit operator bool() const { return buffer != VK_NULL_HANDLE; }

  // Copies bytes in: memcpy when mapped, else a staging copy (waits).
  void upload(const void* data, VkDeviceSize bytes, VkDeviceSize offset = 0);
  // Copies bytes out (waits).
  void download(void* data, VkDeviceSize bytes, VkDeviceSize offset = 0) const;
};

// An owned texel-buffer view of bytes [offset, offset + range) of a buffer (VK_WHOLE_SIZE: to
// its end), as the passes bind large arrays (a texel fetch is a vectorised gather on
// lavapipe, a storage-buffer load at differing addresses a loop over the SIMD lanes).
struct BufferView {
  const Context* ctx = nullptr;
  VkBufferView view = VK_NULL_HANDLE;

  BufferView() = default;
  BufferView(const Context& ctx, VkBuffer buffer, VkFormat format, VkDeviceSize offset = 0,
             VkDeviceSize range = VK_WHOLE_SIZE);
  ~BufferView();
  BufferView(BufferView&& o) noexcept;
  BufferView& operator=(BufferView&& o) noexcept;
  BufferView(const BufferView&) = delete;
  BufferView& operator=(const BufferView&) = delete;
  explicit operator bool() const { return view != VK_NULL_HANDLE; }
};

struct Image {
  const Context* ctx = nullptr;
  VkImage image = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;
  VkExtent2D extent{};
  uint32_t layers = 1;
  uint32_t mips = 1;

  Image() = default;
  Image(const Context& ctx, VkFormat format, VkExtent2D extent, VkImageUsageFlags usage,
        uint32_t mips = 1, uint32_t layers = 1, bool cube = false, const char* name = nullptr);
  ~Image();
  Image(Image&& o) noexcept;
  Image& operator=(Image&& o) noexcept;
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;
  explicit operator bool() const { return image != VK_NULL_HANDLE; }
};

// Uploads RGBA8 pixels into a sampled image, generates mips, leaves it in
// SHADER_READ_ONLY_OPTIMAL. format: VK_FORMAT_R8G8B8A8_SRGB or _UNORM.
Image createTexture2D(const Context& ctx, const uint8_t* rgba8, uint32_t width, uint32_t height,
                      VkFormat format, const char* name = nullptr);

VkSampler createSampler(const Context& ctx, VkFilter filter, VkSamplerAddressMode mode,
                        bool compareDepth = false, float maxLod = VK_LOD_CLAMP_NONE);

VkImageAspectFlags aspectOf(VkFormat format);

}  // namespace bounce::vk
