#pragma once
// The radiosity GI of one bake as frame-graph nodes: RadiosityPasses composes the chain that
// RadiosityOptions choose (gi_choice.h) from the node classes beside it, each in its own file:
//   gi inject                      inject.h           B0 per patch from the frame's lights
//   gi gather                      matrix_gather.h    H = T B0 (multi-bounce matrix)
//   or gi bounce 1..K              iterative_bounces.h  the classic gather (K products with F)
//   or gi temporal prep + temporal temporal_gather.h  alias-table samples of T, over frames
//   [gi first bounce]              first_bounce.h     H += F B0 where the blocks hold T - F
//   gi spread                      spread.h           H to the render vertices
//   or gi radiosity + vertex gather  vertex_gather.h  the final gather at the vertices
// It owns what several nodes share - the patches' albedo and emission, B0 and H - and builds
// every node and resource from the bake at construction; bytes() is what they hold on the GPU.
// The renderer adds the chain only on frames whose lights changed (or when asked), so a static
// scene runs no GI dispatch after its first frame.
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/bake.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/gi_chain.h"
#include "passes/radiosity/gi_choice.h"
#include "passes/radiosity/temporal_gather.h"
#include "passes/shadow_maps.h"
#include "shaders/shared.h"

namespace bounce::passes {

class InjectPass;
class MatrixGather;
class IterativeBounces;
class FirstBounce;
class SpreadPass;
class VertexGather;

class RadiosityPasses : public GiChain {
 public:
  // Throws bounce::Error if the bake lacks what the method needs (a matrix, form factors) or
  // its sizes disagree with the render scene's vertex count.
  RadiosityPasses(const vk::Context& ctx, const bake::Bake& bake, uint32_t renderVertexCount,
                  const RadiosityOptions& options = {});
  ~RadiosityPasses() override;

  // Adds the chain; returns the version of `vertexIndirect` its last node wrote (forward reads
  // that one). `frame` is copied into the injection's uniforms.
  fg::BufferHandle addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame, const ShadowMapsOutput& shadows,
                              fg::BufferHandle vertexIndirect) override;

  uint32_t patchCount() const { return n_; }
  VkDeviceSize bytes() const override;  // GPU memory of the GI resources (matrix, patch data, buffers)
  // Frames the passes must run after the lights last changed: 1, or for the temporal method
  // until its estimate has settled (bake::settleFrames).
  uint32_t settleFrames() const override;
  TemporalGather* temporal() { return temporal_.get(); }  // GiMethod::Temporal, else null
  const TemporalGather* temporal() const { return temporal_.get(); }
  // Of the last GI frame (waits for nothing: call after the frame's fence).
  std::vector<glm::vec3> readPrimary() const;     // B0 per patch
  // B0 per sample point (patch-major) where the first bounce gathers sender samples, else empty
  std::vector<glm::vec3> readPrimarySamples() const;
  std::vector<glm::vec3> readIrradiance() const;  // H per patch

 private:
  uint32_t n_ = 0;
  bool uniformH_ = false;  // H is bound as a uniform buffer (gi::rowVectorBuffer)
  vk::Buffer patches_, primary_, irradiance_;  // GiPatch, B0 and H per patch
  std::unique_ptr<InjectPass> inject_;
  std::unique_ptr<MatrixGather> gather_;         // MultiBounce
  std::unique_ptr<IterativeBounces> bounces_;    // Iterative
  std::unique_ptr<TemporalGather> temporal_;     // Temporal
  std::unique_ptr<FirstBounce> firstBounce_;     // a compressed matrix without its first bounce
  std::unique_ptr<SpreadPass> spread_;           // without a vertex gather
  std::unique_ptr<VertexGather> vertexGather_;   // the bake's vertex gather
};

}  // namespace bounce::passes
