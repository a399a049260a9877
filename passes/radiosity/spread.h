#pragma once
// gi spread: the patches' irradiance H to the render vertices, each a weighted blend of up to
// 4 patches (the bake's vertex weights: patches.h), into the per-vertex buffer forward
// shading reads. H comes from a uniform buffer where it fits (gi_spread.comp), else from a
// storage buffer (gi_spread_wide.comp).
#include <cstdint>

#include "engine/bake/patches.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"

namespace bounce::passes {

class SpreadPass {
 public:
  // hUniform: whether H is bound as a uniform buffer (gi::rowVectorBuffer decided). Throws
  // bounce::Error if a vertex names a patch the set does not have.
  SpreadPass(const vk::Context& ctx, const bake::PatchSet& patches, bool hUniform);

  // Returns the version of vertexIndirect written (vec4 per render vertex).
  fg::BufferHandle addToGraph(fg::Graph& graph, fg::BufferHandle h, fg::BufferHandle vertexIndirect);

  VkDeviceSize bytes() const { return weights_.size; }

 private:
  const vk::Context& ctx_;
  bool hUniform_ = false;
  uint32_t vertices_ = 0;
  vk::Buffer weights_;
  vk::Pipeline pipeline_;
};

}  // namespace bounce::passes
