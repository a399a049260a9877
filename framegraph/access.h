#pragma once
// Semantic accesses and the one table that maps each to Vulkan synchronization2 terms
// (stage, access mask, image layout) and to the usage flag it requires. Passes name what
// they do ("sampled in a fragment shader"); barriers and usage flags follow from the table.
// Storage images always use GENERAL, so storage read/write chains need no layout changes.
#include <vulkan/vulkan.h>

#include <cstdint>

namespace bounce::fg {

enum class Access : uint8_t {
  // Only as an import's initial access: nothing known; contents may be discarded (images
  // start from UNDEFINED) and the first use waits for all earlier commands.
  None,
  // Reads.
  IndirectArgs,
  IndexBuffer,
  VertexBuffer,
  UniformBuffer,  // any shader stage
  StorageReadCompute,
  StorageReadVertex,
  StorageReadFragment,
  SampledCompute,
  SampledFragment,
  TexelReadCompute,  // a buffer read as a uniform texel buffer in compute
  DepthRead,  // depth test without depth writes
  TransferSrc,
  // Writes: each write makes a new version of the resource.
  ColorAttachment,          // keeps previous contents (blending / LOAD), see readsPrevious
  DepthAttachment,          // keeps previous contents (depth test against earlier passes)
  StorageWriteCompute,      // overwrites: the previous contents are not needed
  StorageReadWriteCompute,  // read-modify-write
  TransferDst,              // overwrites
  // Only as an import's final access (state the graph leaves the resource in).
  Present,   // swapchain image: PRESENT_SRC_KHR
  HostRead,  // read back on the host after the frame's fence
  Count
};

struct AccessInfo {
  const char* name;
  VkPipelineStageFlags2 stage;
  VkAccessFlags2 access;
  VkImageLayout layout;             // for images
  VkBufferUsageFlags bufferUsage;   // 0: not valid on buffers
  VkImageUsageFlags imageUsage;     // 0: not valid on images (None/Present/HostRead excepted)
  bool write;                       // makes a new version
  bool readsPrevious;               // a write that needs the previous version's contents
  bool finalOnly;                   // only valid as an import's initial/final access
};

const AccessInfo& accessInfo(Access a);
inline VkImageLayout layoutOf(Access a) { return accessInfo(a).layout; }
inline const char* accessName(Access a) { return accessInfo(a).name; }

// Aspect of an image format (depth, depth|stencil, stencil or colour).
VkImageAspectFlags aspectOfFormat(VkFormat format);

}  // namespace bounce::fg
