#pragma once
// The far field on the GPU (engine/local/far_field.h): after the local set's nodes, `bounces`
// times
//   gi local far clusters    per cluster: the area-weighted radiosity B0 + b of its patches
//   gi local far irradiance  per patch outside the set: H = sum over its far row of F_jc B_c,
//                            and its bounced light b = rho H for the next bounce
// so a patch never in the set (or long out of it) is lit by what its row sees, at the
// clusters' resolution, over several bounces. CPU reference: local::farBounces.
#include <vector>

#include "engine/local/far_field.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"

namespace bounce::passes {

class FarFieldPass {
 public:
  // area: per scene patch; bounces: far-field bounces per GI frame (each a clusters pass and an
  // irradiance pass), 1..16. Throws bounce::Error for sizes that disagree.
  FarFieldPass(const vk::Context& ctx, const local::FarField& far, const std::vector<float>& area,
               uint32_t bounces = 3);

  // b0: vec4 per scene patch; bounced: vec4 per scene patch, read and written (outside
  // patches get rho H); members: uint per scene patch; patches: GiPatch per scene patch; h:
  // read and written. Returns the version of h written.
  fg::BufferHandle addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle bounced,
                              fg::BufferHandle members, fg::BufferHandle patches, fg::BufferHandle h);

  VkDeviceSize bytes() const;

 private:
  const vk::Context& ctx_;
  uint32_t patches_ = 0, clusters_ = 0, clusterSize_ = 0, bounces_ = 0;
  vk::Buffer area_, rowStart_, rows_, clusterRadiosity_;
  vk::Pipeline clustersPipe_, irradiancePipe_;
};

}  // namespace bounce::passes
