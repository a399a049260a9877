#pragma once
// gi first bounce: H += F B0 from F's non-zeros, where the compressed matrix leaves the first
// bounce out (its blocks encode T - F: docs/bake-format.md), after gi gather or gi temporal.
// With sender samples (the bake's senderFormFactors) the columns are (patch, sample) pairs and
// the input each injection sample's own B0, which this node owns and gi inject writes.
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/bake.h"
#include "engine/vk/binding_limits.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/radiosity/sparse_rows.h"

namespace bounce::passes {

class FirstBounce {
 public:
  // b0: the buffer gi inject writes B0 into (read through a texel view without sender samples).
  // Throws bounce::Error if the form factors do not match the patches or the device.
  FirstBounce(const vk::Context& ctx, const bake::Bake& bake, const vk::Buffer& b0, const vk::BindingLimits& limits);

  bool senderSamples() const { return senderSamples_; }
  // With sender samples: the samples' B0 (vec4 each, patch-major), gi inject's target.
  fg::BufferHandle importSampleB0(fg::Graph& graph) const;
  // input: B0, or the samples' B0 as gi inject wrote them; h: read and written (H += F input).
  // Returns the version of h written.
  fg::BufferHandle addToGraph(fg::Graph& graph, fg::BufferHandle input, fg::BufferHandle h);

  // The samples' B0 of the last frame (empty without sender samples).
  std::vector<glm::vec3> readSampleB0() const;
  VkDeviceSize bytes() const;

 private:
  const vk::Context& ctx_;
  bool senderSamples_ = false;
  uint32_t sampleCount_ = 0;
  SparseRows rows_;
  vk::Buffer sampleB0_;
  vk::BufferView inputView_;  // of B0 or of sampleB0_
  vk::Pipeline pipeline_;
};

}  // namespace bounce::passes
