#pragma once
// gi inject: the primary radiosity B0 of every patch - the frame's lights sampled through the
// shadow maps at the bake's light-injection points (a workgroup holds whole patches), plus
// the patch's emission. Where the chain needs them it also writes
//   x = B0 times the compressed matrix's column colour factors (what gi gather reads), and
//   each injection sample's own B0 (what gi first bounce over sender samples reads).
#include <cstdint>

#include "engine/bake/patches.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/shadow_maps.h"
#include "shaders/shared.h"

namespace bounce::passes {

class InjectPass {
 public:
  // Throws bounce::Error if the patch set's samples do not fit the shader (1..64 per patch).
  InjectPass(const vk::Context& ctx, const bake::PatchSet& patches);
  ~InjectPass();

  struct Targets {
    fg::BufferHandle b0;                // vec4 per patch (the padding is not written)
    fg::BufferHandle columnColours, x;  // both or neither: x = B0 * column colours
    fg::BufferHandle sampleB0;          // vec4 per injection sample, patch-major; or none
  };
  // `patches`: GiPatch per patch (albedo, emission). Returns the versions it wrote.
  Targets addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame, const ShadowMapsOutput& shadows,
                     fg::BufferHandle patches, const Targets& targets);

  VkDeviceSize bytes() const;

 private:
  const vk::Context& ctx_;
  uint32_t n_ = 0, samplesPerPatch_ = 0;
  vk::Buffer uniforms_, samples_;
  vk::Pipeline pipeline_;
  VkSampler shadowSampler_ = VK_NULL_HANDLE;
};

}  // namespace bounce::passes
