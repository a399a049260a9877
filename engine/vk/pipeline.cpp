#include "engine/vk/pipeline.h"

#include <string>
#include <utility>

#include "engine/error.h"
#include "engine/vk/check.h"
#include "engine/vk/context.h"
#include "engine/vk/spirv_reflect.h"

namespace bounce::vk {

VkShaderModule createShaderModule(const Context& ctx, std::span<const uint32_t> spirv) {
  VkShaderModuleCreateInfo ci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  ci.codeSize = spirv.size_bytes();
  ci.pCode = spirv.data();
  VkShaderModule m;
  BOUNCE_VK(vkCreateShaderModule(ctx.device(), &ci, nullptr, &m));
  return m;
}

Pipeline::~Pipeline() {
  if (!ctx) return;
  VkDevice d = ctx->device();
  if (pipeline) vkDestroyPipeline(d, pipeline, nullptr);
  if (layout) vkDestroyPipelineLayout(d, layout, nullptr);
  if (setLayout) vkDestroyDescriptorSetLayout(d, setLayout, nullptr);
}

Pipeline::Pipeline(Pipeline&& o) noexcept { *this = std::move(o); }

Pipeline& Pipeline::operator=(Pipeline&& o) noexcept {
  if (this != &o) {
    this->~Pipeline();
    ctx = std::exchange(o.ctx, nullptr);
    pipeline = std::exchange(o.pipeline, VK_NULL_HANDLE);
    layout = std::exchange(o.layout, VK_NULL_HANDLE);
    setLayout = std::exchange(o.setLayout, VK_NULL_HANDLE);
    bindPoint = o.bindPoint;
  }
  return *this;
}

namespace {

void createLayout(const Context& ctx, Pipeline& p, const std::vector<Binding>& bindings, uint32_t pushBytes,
                  VkShaderStageFlags pushStages) {
  std::vector<VkDescriptorSetLayoutBinding> b;
  for (const Binding& x : bindings) b.push_back({x.binding, x.type, x.count, x.stages, nullptr});
  VkDescriptorSetLayoutCreateInfo sci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  sci.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  sci.bindingCount = uint32_t(b.size());
  sci.pBindings = b.data();
  BOUNCE_VK(vkCreateDescriptorSetLayout(ctx.device(), &sci, nullptr, &p.setLayout));
  VkPushConstantRange range{pushStages, 0, pushBytes};
  VkPipelineLayoutCreateInfo lci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  lci.setLayoutCount = 1;
  lci.pSetLayouts = &p.setLayout;
  lci.pushConstantRangeCount = pushBytes ? 1 : 0;
  lci.pPushConstantRanges = &range;
  BOUNCE_VK(vkCreatePipelineLayout(ctx.device(), &lci, nullptr, &p.layout));
}

}  // namespace

Pipeline createComputePipeline(const Context& ctx, std::span<const uint32_t> spirv,
                               const std::vector<Binding>& bindings, uint32_t pushConstantBytes, const char* name) {
  Pipeline p;
  p.ctx = &ctx;
  p.bindPoint = VK_PIPELINE_BIND_POINT_COMPUTE;
  createLayout(ctx, p, bindings, pushConstantBytes, VK_SHADER_STAGE_COMPUTE_BIT);
  VkShaderModule module = createShaderModule(ctx, spirv);
  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = module;
  ci.stage.pName = "main";
  ci.layout = p.layout;
  VkResult r = vkCreateComputePipelines(ctx.device(), VK_NULL_HANDLE, 1, &ci, nullptr, &p.pipeline);
  vkDestroyShaderModule(ctx.device(), module, nullptr);
  BOUNCE_VK(r);
  ctx.setName(VK_OBJECT_TYPE_PIPELINE, uint64_t(p.pipeline), name);
  return p;
}

Pipeline createComputePipeline(const Context& ctx, std::span<const uint32_t> spirv, const char* name) {
  const std::string what = name ? name : "compute shader";
  const SpirvReflection shader = reflectSpirv(spirv, what);
  if (shader.stage != VK_SHADER_STAGE_COMPUTE_BIT) throw Error("SPIR-V of " + what + ": not a compute shader");
  for (const Binding& b : shader.bindings)
    if (b.count == 0)
      throw Error("SPIR-V of " + what + ": binding " + std::to_string(b.binding) +
                  " is a runtime-sized array; give its count with an explicit binding list");
  return createComputePipeline(ctx, spirv, shader.bindings, shader.pushConstantBytes, name);
}

Pipeline createGraphicsPipeline(const Context& ctx, const GraphicsPipelineDesc& d) {
  Pipeline p;
  p.ctx = &ctx;
  p.bindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  createLayout(ctx, p, d.bindings, d.pushConstantBytes, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT);

  VkShaderModule vs = createShaderModule(ctx, d.vertexSpirv);
  VkShaderModule fs = d.fragmentSpirv.empty() ? VK_NULL_HANDLE : createShaderModule(ctx, d.fragmentSpirv);
  VkPipelineShaderStageCreateInfo stages[2]{};
  const VkStructureType stageInfo = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  stages[0] = {stageInfo, nullptr, 0, VK_SHADER_STAGE_VERTEX_BIT, vs, "main"};
  stages[1] = {stageInfo, nullptr, 0, VK_SHADER_STAGE_FRAGMENT_BIT, fs, "main"};

  VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  vi.vertexBindingDescriptionCount = uint32_t(d.vertexBindings.size());
  vi.pVertexBindingDescriptions = d.vertexBindings.data();
  vi.vertexAttributeDescriptionCount = uint32_t(d.vertexAttributes.size());
  vi.pVertexAttributeDescriptions = d.vertexAttributes.data();
  VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  vp.viewportCount = 1;
  vp.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  rs.polygonMode = VK_POLYGON_MODE_FILL;
  rs.cullMode = d.cullMode;
  rs.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  rs.lineWidth = 1.0f;
  rs.depthBiasEnable = d.depthBias;
  rs.depthClampEnable = d.depthClamp;
  VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  ds.depthTestEnable = d.depthTest;
  ds.depthWriteEnable = d.depthWrite;
  ds.depthCompareOp = d.depthCompare;
  std::vector<VkPipelineColorBlendAttachmentState> blends(d.colorFormats.size());
  for (auto& b : blends) b.colorWriteMask = 0xF;
  VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  cb.attachmentCount = uint32_t(blends.size());
  cb.pAttachments = blends.data();
  std::vector<VkDynamicState> dyn{VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  if (d.depthBias) dyn.push_back(VK_DYNAMIC_STATE_DEPTH_BIAS);
  VkPipelineDynamicStateCreateInfo dy{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dy.dynamicStateCount = uint32_t(dyn.size());
  dy.pDynamicStates = dyn.data();
  VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
  rendering.colorAttachmentCount = uint32_t(d.colorFormats.size());
  rendering.pColorAttachmentFormats = d.colorFormats.data();
  rendering.depthAttachmentFormat = d.depthFormat;

  VkGraphicsPipelineCreateInfo ci{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO, &rendering};
  ci.stageCount = fs ? 2 : 1;
  ci.pStages = stages;
  ci.pVertexInputState = &vi;
  ci.pInputAssemblyState = &ia;
  ci.pViewportState = &vp;
  ci.pRasterizationState = &rs;
  ci.pMultisampleState = &ms;
  ci.pDepthStencilState = &ds;
  ci.pColorBlendState = &cb;
  ci.pDynamicState = &dy;
  ci.layout = p.layout;
  VkResult r = vkCreateGraphicsPipelines(ctx.device(), VK_NULL_HANDLE, 1, &ci, nullptr, &p.pipeline);
  vkDestroyShaderModule(ctx.device(), vs, nullptr);
  if (fs) vkDestroyShaderModule(ctx.device(), fs, nullptr);
  BOUNCE_VK(r);
  ctx.setName(VK_OBJECT_TYPE_PIPELINE, uint64_t(p.pipeline), d.name);
  return p;
}

void setViewportAndScissor(VkCommandBuffer cmd, VkExtent2D extent) {
  const VkViewport vp{0, 0, float(extent.width), float(extent.height), 0, 1};
  const VkRect2D sc{{0, 0}, extent};
  vkCmdSetViewport(cmd, 0, 1, &vp);
  vkCmdSetScissor(cmd, 0, 1, &sc);
}

DescriptorWrites::Entry& DescriptorWrites::add(uint32_t binding, VkDescriptorType type) {
  Entry& e = entries_.emplace_back();
  e.write = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  e.write.dstBinding = binding;
  e.write.descriptorCount = 1;
  e.write.descriptorType = type;
  return e;
}

DescriptorWrites& DescriptorWrites::buffer(uint32_t binding, VkDescriptorType type, VkBuffer buffer,
                                           VkDeviceSize offset, VkDeviceSize range) {
  add(binding, type).buffer = {buffer, offset, range};
  return *this;
}

DescriptorWrites& DescriptorWrites::image(uint32_t binding, VkDescriptorType type, VkImageView view,
                                          VkImageLayout layout, VkSampler sampler) {
  add(binding, type).image = {sampler, view, layout};
  return *this;
}

DescriptorWrites& DescriptorWrites::texelBuffer(uint32_t binding, VkDescriptorType type, VkBufferView view) {
  add(binding, type).texel = view;
  return *this;
}

void DescriptorWrites::push(const Context& ctx, VkCommandBuffer cmd, const Pipeline& pipeline) {
  // Pointers are set only now, when the entries no longer move.
  std::vector<VkWriteDescriptorSet> writes;
  writes.reserve(entries_.size());
  for (Entry& e : entries_) {
    const bool isImage = e.write.descriptorType == VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER ||
                         e.write.descriptorType == VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE ||
                         e.write.descriptorType == VK_DESCRIPTOR_TYPE_STORAGE_IMAGE ||
                         e.write.descriptorType == VK_DESCRIPTOR_TYPE_SAMPLER;
    const bool isTexel = e.write.descriptorType == VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER ||
                         e.write.descriptorType == VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER;
    if (isImage) e.write.pImageInfo = &e.image;
    else if (isTexel) e.write.pTexelBufferView = &e.texel;
    else e.write.pBufferInfo = &e.buffer;
    writes.push_back(e.write);
  }
  ctx.fn().cmdPushDescriptorSet(cmd, pipeline.bindPoint, pipeline.layout, 0, uint32_t(writes.size()), writes.data());
}

}  // namespace bounce::vk
