#pragma once
// gi bounce 1..K: the classic iterative gather, the baseline the multi-bounce matrix is
// measured against. Bounce k computes B_k = rho F B_{k-1} from B_0 = B0 and adds F B_{k-1} to
// H, so K products with the form factors F per frame:
//   dense (gi_bounce.comp): F's rows padded to 64 floats, read through texel views of whole
//     64-row groups
//   sparse (gi_bounce_sparse.comp): F's non-zeros alone (SparseRows), the stronger baseline
//     where F is sparse (R rays per patch: at most R non-zeros per row)
#include <cstdint>
#include <vector>

#include "engine/bake/sparse.h"
#include "engine/vk/binding_limits.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/radiosity/sparse_rows.h"

namespace bounce::passes {

class IterativeBounces {
 public:
  // b0: the buffer gi inject writes B0 into (vec4 per padded row), read through a texel view.
  // Throws bounce::Error for bounces outside 1..16 or form factors that do not fit the patches.
  IterativeBounces(const vk::Context& ctx, const bake::SparseMatrix& F, uint32_t patches, int bounces, bool sparse,
                   const vk::Buffer& b0, const vk::BindingLimits& limits);

  // patches: GiPatch per patch (the albedo of each bounce); b0 and h as imported from the
  // buffers given. Returns the version of h written.
  fg::BufferHandle addToGraph(fg::Graph& graph, fg::BufferHandle patches, fg::BufferHandle b0, fg::BufferHandle h);

  VkDeviceSize bytes() const;

 private:
  const vk::Context& ctx_;
  int bounces_ = 0;
  bool sparse_ = false;
  uint32_t n_ = 0, padded_ = 0;
  vk::Pipeline pipeline_;
  SparseRows sparseF_;                   // sparse
  vk::Buffer denseF_;                    // dense: padded rows
  std::vector<vk::UnitChunk> denseChunks_;  // dense: groups of 64 rows
  std::vector<vk::BufferView> denseViews_;
  vk::Buffer ping_[2];  // B_k, alternating
  vk::BufferView pingViews_[2], b0View_;
};

}  // namespace bounce::passes
