#pragma once
// Forward shading node: draws the scene into a scene-linear HDR image with direct light per
// pixel (shadow-mapped) and the GI passes' indirect irradiance times the pixel's albedo.
#include "engine/render/gpu_scene.h"
#include "engine/vk/pipeline.h"
#include "framegraph/graph.h"
#include "passes/shadow_maps.h"
#include "shaders/shared.h"

namespace bounce::passes {

inline constexpr VkFormat kHdrFormat = VK_FORMAT_R16G16B16A16_SFLOAT;
inline constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;

struct ForwardInputs {
  ShadowMapsOutput shadows;
  // Indirect irradiance per scene vertex (vec4, rgb used), read in the vertex stage.
  fg::BufferHandle indirect;
  VkExtent2D extent{};
};

struct ForwardOutput {
  fg::ImageHandle hdr;    // kHdrFormat, radiance
  fg::ImageHandle depth;  // reverse-Z depth
};

class ForwardPass {
 public:
  ForwardPass(const vk::Context& ctx, const render::GpuScene& scene);
  ~ForwardPass();

  // `frame` is copied into the pass's uniform buffer now (bounce keeps one frame in flight,
  // so the previous frame has finished reading it).
  ForwardOutput addToGraph(fg::Graph& graph, const ForwardInputs& in, const gpu::FrameUniforms& frame);

 private:
  const vk::Context& ctx_;
  const render::GpuScene& scene_;
  vk::Pipeline pipeline_, doubleSided_;
  vk::Buffer uniforms_;
  VkSampler shadowSampler_ = VK_NULL_HANDLE;
};

}  // namespace bounce::passes
