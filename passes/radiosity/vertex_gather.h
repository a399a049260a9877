#pragma once
// The vertex gather, where the bake has one (form_factors.h, computeVertexGather): the final
// gather of radiosity at the render vertices, which resolves indirect light finer than the
// patches. It replaces gi spread:
//   gi radiosity:     B = B0 + rho H per patch (gi_radiosity.comp)
//   gi vertex gather: each vertex's own sparse row over B (entries: patch | ray count << 22),
//                     read through texel views of chunks of whole rows (gi_vertex_gather.comp)
#include <cstdint>

#include "engine/bake/bake.h"
#include "engine/vk/binding_limits.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/radiosity/sparse_rows.h"

namespace bounce::passes {

class VertexGather {
 public:
  // Throws bounce::Error if the bake's vertex gather does not match its vertices and patches.
  VertexGather(const vk::Context& ctx, const bake::Bake& bake, const vk::BindingLimits& limits);

  // b0, h: vec4 per patch; patches: GiPatch per patch. Returns the version of vertexIndirect
  // written.
  fg::BufferHandle addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h, fg::BufferHandle patches,
                              fg::BufferHandle vertexIndirect);

  VkDeviceSize bytes() const { return rows_.bytes() + radiosity_.size; }

 private:
  const vk::Context& ctx_;
  uint32_t n_ = 0, padded_ = 0;
  float scale_ = 0;  // 1 / rays per vertex
  SparseRows rows_;
  vk::Buffer radiosity_;  // B per patch
  vk::BufferView radiosityView_;
  vk::Pipeline radiosityPipe_, gatherPipe_;
};

}  // namespace bounce::passes
