#pragma once
// Display node: scene-linear HDR -> display-encoded colour through OpenColorIO (the GLSL
// OpenColorIO generates is compiled at run time by glslang), with an exposure control.
// Writes a colour target: the swapchain image, or an offscreen image for headless runs.
#include <map>
#include <string>

#include "engine/colour/display_transform.h"
#include "engine/vk/pipeline.h"
#include "framegraph/graph.h"

namespace bounce::passes {

class DisplayPass {
 public:
  DisplayPass(const vk::Context& ctx, const std::string& view = "Standard");
  ~DisplayPass();

  // Writes `target` (a UNORM colour image; OCIO already applied the sRGB curve), or a new
  // transient "display" image of `extent` when target is invalid; returns the written version.
  fg::ImageHandle addToGraph(fg::Graph& graph, fg::ImageHandle hdr, fg::ImageHandle target,
                             VkFormat targetFormat, VkExtent2D extent, float exposureEV);

  const colour::DisplayTransform& transform() const { return transform_; }

 private:
  const vk::Pipeline& pipelineFor(VkFormat format);

  const vk::Context& ctx_;
  colour::DisplayTransform transform_;
  std::vector<uint32_t> fragmentSpirv_;
  std::map<VkFormat, vk::Pipeline> pipelines_;
  VkSampler sampler_ = VK_NULL_HANDLE;
};

}  // namespace bounce::passes
