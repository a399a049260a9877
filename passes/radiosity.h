#pragma once
// The radiosity GI nodes (issue 3; ../shared/design/methods.md sections 1 and 5):
//   gi inject  - primary radiosity per patch B0 from the frame's lights, sampled through the
//                shadow maps at the bake's sample points, plus emission
//   gi gather  - incident indirect irradiance per patch H = T B0: one product with the
//                multi-bounce matrix T (block-compressed or dense fp32), whatever the bounces
//                (compressed: after "gi gather prep", B0 times the column colour factors)
//     or gi bounce 1..K - the classic iterative gather (K products with F), the baseline
//   gi spread  - H to the render vertices (up to 4 patches each), the buffer forward reads
// The renderer adds them only when the lights changed (or when asked), so a static scene
// runs no GI dispatch after its first frame. Every resource is created from a bake::Bake at
// construction; bytes() is what they hold on the GPU.
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/bake.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/shadow_maps.h"
#include "shaders/shared.h"

namespace bounce::passes {

enum class GiMethod { MultiBounce, Iterative };

struct RadiosityOptions {
  GiMethod method = GiMethod::MultiBounce;
  int iterativeBounces = 3;  // GiMethod::Iterative: K products with F per frame (1..16)
};

class RadiosityPasses {
 public:
  // Throws bounce::Error if the bake lacks what the method needs (a matrix, form factors) or
  // its sizes disagree with the render scene's vertex count.
  RadiosityPasses(const vk::Context& ctx, const bake::Bake& bake, uint32_t renderVertexCount,
                  const RadiosityOptions& options = {});
  ~RadiosityPasses();

  // Adds inject -> gather (or bounces) -> spread; returns the version of `vertexIndirect`
  // the spread wrote (forward reads that one). `frame` is copied into the pass's uniforms.
  fg::BufferHandle addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame, const ShadowMapsOutput& shadows,
                              fg::BufferHandle vertexIndirect);

  uint32_t patchCount() const { return n_; }
  VkDeviceSize bytes() const;  // GPU memory of the GI resources (matrix, patch data, buffers)
  // Of the last GI frame (waits for nothing: call after the frame's fence).
  std::vector<glm::vec3> readPrimary() const;     // B0 per patch
  std::vector<glm::vec3> readIrradiance() const;  // H per patch

 private:
  struct Chunk {
    uint32_t firstRow = 0, rows = 0;
    VkDeviceSize offset = 0, range = 0;  // bytes of the matrix binding
    uint32_t firstWord = 0;              // compressed: word offset of the binding
  };
  std::vector<Chunk> rowChunks(uint32_t rowBytes) const;  // dense matrices (rows of rowBytes)
  void addGather(fg::Graph& graph, fg::BufferHandle& b0, fg::BufferHandle& h);
  void addBounces(fg::Graph& graph, fg::BufferHandle patches, fg::BufferHandle& b0, fg::BufferHandle& h);

  const vk::Context& ctx_;
  RadiosityOptions options_;
  uint32_t n_ = 0, padded_ = 0, vertices_ = 0, samplesPerPatch_ = 0;
  VkDeviceSize maxRange_ = 0;
  bool compressed_ = false;
  uint32_t blockSize_ = 0;
  float globalScale_ = 1;
  vk::Pipeline inject_, prepare_, gather_, gatherDense_, bounce_, spread_;
  vk::Buffer uniforms_, patches_, samples_, weights_, primary_, irradiance_, ping_[2];
  vk::Buffer blockRowStart_, blockColumn_, blockData_, rowColour_, columnColour_;  // compressed matrix
  vk::Buffer scaled_;  // per frame: B0 * column colours
  vk::Buffer dense_[3];                                  // dense matrix, or F (iterative) in [0]
  std::vector<Chunk> chunks_;
  VkSampler shadowSampler_ = VK_NULL_HANDLE;
};

}  // namespace bounce::passes
