#include "passes/radiosity/buffers.h"

#include "engine/vk/context.h"

namespace bounce::passes::gi {

vk::Buffer uploadBuffer(const vk::Context& ctx, const void* data, VkDeviceSize bytes, const char* name,
                        VkBufferUsageFlags extraUsage) {
  vk::Buffer b(ctx, std::max<VkDeviceSize>(bytes, 16), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | extraUsage,
               vk::MemoryUse::DeviceLocal, name);
  b.upload(data, bytes);
  return b;
}

vk::Buffer zeroedBuffer(const vk::Context& ctx, VkDeviceSize bytes, const char* name, VkBufferUsageFlags extraUsage) {
  const std::vector<uint8_t> zeros(bytes, 0);
  return uploadBuffer(ctx, zeros, name, extraUsage);
}

vk::Buffer rowVectorBuffer(const vk::Context& ctx, uint32_t rows, bool& uniform, const char* name,
                           VkBufferUsageFlags otherwise) {
  uniform = rows <= kUniformVectorRows && ctx.properties().limits.maxUniformBufferRange >= kUniformVectorRows * 16;
  const VkDeviceSize bytes = uniform ? kUniformVectorRows * 16 : VkDeviceSize(rows) * 16;
  return zeroedBuffer(ctx, bytes, name, uniform ? VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT : otherwise);
}

std::vector<vk::UnitChunk> rowGroupChunks(uint32_t n, VkDeviceSize rowBytes, const vk::BindingLimits& limits,
                                          bool texel, const std::string& what) {
  auto start = [n, rowBytes](uint32_t group) { return std::min(group * kGroup, n) * rowBytes; };
  return vk::chunkUnits((n + kGroup - 1) / kGroup,
                        {texel ? vk::texelLayout(limits, 16, start) : vk::storageLayout(limits, 16, start)}, what);
}

std::vector<glm::vec3> readVec3(const vk::Buffer& b, uint32_t n) {
  std::vector<glm::vec4> v(n);
  b.download(v.data(), VkDeviceSize(n) * sizeof(glm::vec4));
  return std::vector<glm::vec3>(v.begin(), v.end());
}

vk::DescriptorWrites& storageBuffers(vk::DescriptorWrites& writes, uint32_t first,
                                     std::initializer_list<VkBuffer> buffers) {
  for (VkBuffer b : buffers) writes.buffer(first++, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, b);
  return writes;
}

void dispatch(const vk::Context& ctx, VkCommandBuffer cmd, const vk::Pipeline& p, vk::DescriptorWrites& writes,
              const void* push, uint32_t pushBytes, uint32_t groupsX) {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
  writes.push(ctx, cmd, p);
  vkCmdPushConstants(cmd, p.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, pushBytes, push);
  vkCmdDispatch(cmd, groupsX, 1, 1);
}

VkDeviceSize bytesOf(std::initializer_list<const vk::Buffer*> buffers) {
  VkDeviceSize total = 0;
  for (const vk::Buffer* b : buffers)
    if (*b) total += b->size;
  return total;
}

}  // namespace bounce::passes::gi
