#pragma once
// Small builders for the pipelines bounce's passes use: shader modules from SPIR-V,
// push-descriptor set layouts, compute pipelines and dynamic-rendering graphics pipelines.
// Owned objects are destroyed by Pipeline's destructor.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <vector>

namespace bounce::vk {

class Context;

VkShaderModule createShaderModule(const Context& ctx, std::span<const uint32_t> spirv);

struct Binding {
  uint32_t binding;
  VkDescriptorType type;
  VkShaderStageFlags stages;
  uint32_t count = 1;
};

// A pipeline with its layout and one push-descriptor set layout (set 0).
struct Pipeline {
  const Context* ctx = nullptr;
  VkPipeline pipeline = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
  VkPipelineBindPoint bindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;

  Pipeline() = default;
  ~Pipeline();
  Pipeline(Pipeline&& o) noexcept;
  Pipeline& operator=(Pipeline&& o) noexcept;
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;
};

struct GraphicsPipelineDesc {
  std::span<const uint32_t> vertexSpirv;
  std::span<const uint32_t> fragmentSpirv;  // empty: depth-only
  std::vector<Binding> bindings;
  uint32_t pushConstantBytes = 0;
  std::vector<VkVertexInputBindingDescription> vertexBindings;
  std::vector<VkVertexInputAttributeDescription> vertexAttributes;
  std::vector<VkFormat> colorFormats;
  VkFormat depthFormat = VK_FORMAT_UNDEFINED;
  VkCullModeFlags cullMode = VK_CULL_MODE_BACK_BIT;
  bool depthTest = true;
  bool depthWrite = true;
  VkCompareOp depthCompare = VK_COMPARE_OP_GREATER_OR_EQUAL;  // reverse Z
  bool depthBias = false;
  bool depthClamp = false;
  const char* name = nullptr;
};

Pipeline createGraphicsPipeline(const Context& ctx, const GraphicsPipelineDesc& desc);

Pipeline createComputePipeline(const Context& ctx, std::span<const uint32_t> spirv,
                               const std::vector<Binding>& bindings, uint32_t pushConstantBytes,
                               const char* name = nullptr);

// The same with the layout read from the shader (engine/vk/spirv_reflect.h): its set-0
// bindings and its push-constant block, all in the compute stage. Throws bounce::Error naming
// `name` for SPIR-V that reflectSpirv rejects, that is not a compute shader, or that declares a
// runtime-sized descriptor array (its count is the caller's: use the overload above).
Pipeline createComputePipeline(const Context& ctx, std::span<const uint32_t> spirv, const char* name = nullptr);

// Full-extent viewport (depth 0..1) and scissor, for the dynamic state every pipeline uses.
void setViewportAndScissor(VkCommandBuffer cmd, VkExtent2D extent);

// Push-descriptor writes collected for one vkCmdPushDescriptorSetKHR call.
class DescriptorWrites {
 public:
  DescriptorWrites& buffer(uint32_t binding, VkDescriptorType type, VkBuffer buffer,
                           VkDeviceSize offset = 0, VkDeviceSize range = VK_WHOLE_SIZE);
  DescriptorWrites& image(uint32_t binding, VkDescriptorType type, VkImageView view,
                          VkImageLayout layout, VkSampler sampler = VK_NULL_HANDLE);
  // A uniform or storage texel buffer.
  DescriptorWrites& texelBuffer(uint32_t binding, VkDescriptorType type, VkBufferView view);
  void push(const Context& ctx, VkCommandBuffer cmd, const Pipeline& pipeline);

 private:
  struct Entry {
    VkWriteDescriptorSet write;
    VkDescriptorBufferInfo buffer;
    VkDescriptorImageInfo image;
    VkBufferView texel;
  };
  Entry& add(uint32_t binding, VkDescriptorType type);
  std::vector<Entry> entries_;
};

}  // namespace bounce::vk
