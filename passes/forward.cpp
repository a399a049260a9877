#include "passes/forward.h"

#include <cstring>

#include "engine/vk/context.h"
#include "forward_frag.spv.h"
#include "forward_vert.spv.h"

namespace bounce::passes {

ForwardPass::ForwardPass(const vk::Context& ctx, const render::GpuScene& scene) : ctx_(ctx), scene_(scene) {
  vk::GraphicsPipelineDesc d;
  d.vertexSpirv = spv_forward_vert;
  d.fragmentSpirv = spv_forward_frag;
  const VkShaderStageFlags vf = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  d.bindings = {{0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, vf},
                {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_VERTEX_BIT},
                {2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_SHADER_STAGE_FRAGMENT_BIT},
                {3, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_SHADER_STAGE_FRAGMENT_BIT},
                {4, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_SHADER_STAGE_FRAGMENT_BIT}};
  d.pushConstantBytes = sizeof(gpu::MaterialPush);
  d.vertexBindings = render::GpuScene::vertexBindings();
  d.vertexAttributes = render::GpuScene::vertexAttributes();
  d.colorFormats = {kHdrFormat};
  d.depthFormat = kDepthFormat;
  d.depthCompare = VK_COMPARE_OP_GREATER_OR_EQUAL;  // reverse Z
  d.cullMode = VK_CULL_MODE_BACK_BIT;
  d.name = "forward";
  pipeline_ = vk::createGraphicsPipeline(ctx, d);
  d.cullMode = VK_CULL_MODE_NONE;
  d.name = "forward double-sided";
  doubleSided_ = vk::createGraphicsPipeline(ctx, d);
  uniforms_ = vk::Buffer(ctx, sizeof(gpu::FrameUniforms), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                         vk::MemoryUse::HostVisible, "frame uniforms");
  shadowSampler_ = vk::createSampler(ctx, VK_FILTER_LINEAR, VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE, true);
}

ForwardPass::~ForwardPass() { vkDestroySampler(ctx_.device(), shadowSampler_, nullptr); }

ForwardOutput ForwardPass::addToGraph(fg::Graph& graph, const ForwardInputs& in, const gpu::FrameUniforms& frame) {
  std::memcpy(uniforms_.mapped, &frame, sizeof(frame));
  const fg::BufferHandle ubo =
      graph.importBuffer("frame uniforms", uniforms_.buffer, {sizeof(gpu::FrameUniforms)});
  struct Data {
    fg::BufferHandle ubo, indirect;
    fg::ImageHandle cubes, maps, hdr, depth;
  };
  const VkExtent2D extent = in.extent;
  const auto& data = graph.addPass<Data>(
      "forward",
      [&](fg::PassBuilder& b, Data& d) {
        d.ubo = b.read(ubo, fg::Access::UniformBuffer);
        d.indirect = b.read(in.indirect, fg::Access::StorageReadVertex);
        d.cubes = b.read(in.shadows.cubes, fg::Access::SampledFragment);
        d.maps = b.read(in.shadows.maps, fg::Access::SampledFragment);
        d.hdr = b.write(b.create("hdr", fg::ImageDesc{kHdrFormat, extent}), fg::Access::ColorAttachment);
        d.depth = b.write(b.create("depth", fg::ImageDesc{kDepthFormat, extent}), fg::Access::DepthAttachment);
      },
      [this, extent](const Data& d, fg::PassContext& pc) {
        VkCommandBuffer cmd = pc.cmd;
        VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        color.imageView = pc.view(d.hdr);
        color.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        color.clearValue.color = {{0, 0, 0, 1}};
        VkRenderingAttachmentInfo depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        depth.imageView = pc.view(d.depth);
        depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
        depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        depth.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        depth.clearValue.depthStencil = {0.0f, 0};  // reverse Z: far is 0
        VkRenderingInfo ri{VK_STRUCTURE_TYPE_RENDERING_INFO};
        ri.renderArea = {{0, 0}, extent};
        ri.layerCount = 1;
        ri.colorAttachmentCount = 1;
        ri.pColorAttachments = &color;
        ri.pDepthAttachment = &depth;
        ctx_.fn().cmdBeginRendering(cmd, &ri);
        vk::setViewportAndScissor(cmd, extent);
        scene_.bindGeometry(cmd);
        const vk::Pipeline* bound = nullptr;
        for (const render::Draw& draw : scene_.draws()) {
          const render::GpuMaterial& m = scene_.materials()[draw.material];
          const vk::Pipeline& p = (m.flags & BOUNCE_MATERIAL_DOUBLE_SIDED) ? doubleSided_ : pipeline_;
          if (bound != &p) {
            vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p.pipeline);
            bound = &p;
          }
          vk::DescriptorWrites()
              .buffer(0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, pc.buffer(d.ubo))
              .buffer(1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.indirect))
              .image(2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, m.texture,
                     VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, scene_.sampler())
              .image(3, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pc.view(d.cubes),
                     VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, shadowSampler_)
              .image(4, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pc.view(d.maps),
                     VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, shadowSampler_)
              .push(ctx_, cmd, p);
          gpu::MaterialPush push{};
          push.baseColor = m.baseColor;
          push.emissive = glm::vec4(m.emissive, m.alphaCutoff);
          push.flags.x = m.flags;
          vkCmdPushConstants(cmd, p.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                             sizeof(push), &push);
          vkCmdDrawIndexed(cmd, draw.indexCount, 1, draw.firstIndex, 0, 0);
        }
        ctx_.fn().cmdEndRendering(cmd);
      });
  return {data.hdr, data.depth};
}

}  // namespace bounce::passes
