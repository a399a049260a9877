#include "passes/display.h"

#include <cmath>

#include "engine/vk/context.h"
#include "engine/vk/glsl_compiler.h"
#include "engine/vk/resources.h"
#include "fullscreen_vert.spv.h"
#include "shaders/shared.h"

namespace bounce::passes {
namespace {

std::string displayFragmentSource(const colour::DisplayTransform& transform) {
  colour::GlslOptions options;
  options.paramsBlock = false;  // exposure comes in a push constant
  return "#version 450\n" + transform.glslFunction(options) + R"(
layout(set = 0, binding = 0) uniform sampler2D hdrImage;
layout(push_constant) uniform Push { vec4 params; } push;  // DisplayPush
layout(location = 0) in vec2 vUv;
layout(location = 0) out vec4 outColor;
void main() {
  vec4 linear = textureLod(hdrImage, vUv, 0.0);
  outColor = vec4(bounceDisplay(vec4(linear.rgb, 1.0), push.params.x).rgb, 1.0);
}
)";
}

}  // namespace

DisplayPass::DisplayPass(const vk::Context& ctx, const std::string& view) : ctx_(ctx), transform_(view) {
  fragmentSpirv_ = vk::compileGlsl(displayFragmentSource(transform_), VK_SHADER_STAGE_FRAGMENT_BIT,
                                   "display.frag (OpenColorIO view " + view + ")");
  sampler_ = vk::createSampler(ctx, VK_FILTER_NEAREST, VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE);
}

DisplayPass::~DisplayPass() { vkDestroySampler(ctx_.device(), sampler_, nullptr); }

const vk::Pipeline& DisplayPass::pipelineFor(VkFormat format) {
  auto it = pipelines_.find(format);
  if (it != pipelines_.end()) return it->second;
  vk::GraphicsPipelineDesc d;
  d.vertexSpirv = spv_fullscreen_vert;
  d.fragmentSpirv = fragmentSpirv_;
  d.bindings = {{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_SHADER_STAGE_FRAGMENT_BIT}};
  d.pushConstantBytes = sizeof(gpu::DisplayPush);
  d.colorFormats = {format};
  d.depthTest = false;
  d.depthWrite = false;
  d.cullMode = VK_CULL_MODE_NONE;
  d.name = "display";
  return pipelines_.emplace(format, vk::createGraphicsPipeline(ctx_, d)).first->second;
}

fg::ImageHandle DisplayPass::addToGraph(fg::Graph& graph, fg::ImageHandle hdr, fg::ImageHandle target,
                                        VkFormat targetFormat, VkExtent2D extent, float exposureEV) {
  const vk::Pipeline& pipeline = pipelineFor(targetFormat);
  struct Data {
    fg::ImageHandle hdr, target;
  };
  const float scale = std::exp2(exposureEV);
  const auto& data = graph.addPass<Data>(
      "display",
      [&](fg::PassBuilder& b, Data& d) {
        d.hdr = b.read(hdr, fg::Access::SampledFragment);
        if (!target.valid()) target = b.create("display", fg::ImageDesc{targetFormat, extent});
        d.target = b.write(target, fg::Access::ColorAttachment);
      },
      [this, &pipeline, scale](const Data& d, fg::PassContext& pc) {
        const VkExtent2D extent = pc.desc(d.target).extent;
        VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        color.imageView = pc.view(d.target);
        color.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        color.loadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;  // every pixel is written
        color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        VkRenderingInfo ri{VK_STRUCTURE_TYPE_RENDERING_INFO};
        ri.renderArea = {{0, 0}, extent};
        ri.layerCount = 1;
        ri.colorAttachmentCount = 1;
        ri.pColorAttachments = &color;
        ctx_.fn().cmdBeginRendering(pc.cmd, &ri);
        vk::setViewportAndScissor(pc.cmd, extent);
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline.pipeline);
        vk::DescriptorWrites()
            .image(0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pc.view(d.hdr),
                   VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, sampler_)
            .push(ctx_, pc.cmd, pipeline);
        gpu::DisplayPush push{};
        push.params = glm::vec4(scale, float(extent.width), float(extent.height), 0);
        vkCmdPushConstants(pc.cmd, pipeline.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                           sizeof(push), &push);
        vkCmdDraw(pc.cmd, 3, 1, 0, 0);
        ctx_.fn().cmdEndRendering(pc.cmd);
      });
  return data.target;
}

}  // namespace bounce::passes
