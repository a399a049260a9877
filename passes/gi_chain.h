#pragma once
// What the standard frame (passes/renderer.h) asks of a GI method: its chain of frame-graph
// nodes from the frame's lights and shadow maps to the per-vertex indirect irradiance forward
// shading reads. The radiosity of one bake (passes/radiosity/) and the local matrix of a
// large scene (passes/local_matrix/) are two; a new method is a third, in files of its own.
#include <cstdint>

#include <vulkan/vulkan.h>

#include "engine/camera/camera_pose.h"
#include "framegraph/graph.h"
#include "passes/shadow_maps.h"
#include "shaders/shared.h"

namespace bounce::passes {

class GiChain {
 public:
  virtual ~GiChain() = default;

  // Adds the chain; returns the version of `vertexIndirect` its last node wrote.
  virtual fg::BufferHandle addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame,
                                      const ShadowMapsOutput& shadows, fg::BufferHandle vertexIndirect) = 0;
  // Frames the chain must run after its inputs last changed (1; more for a settling estimate).
  virtual uint32_t settleFrames() const { return 1; }
  // Called on every frame before it is built, with its camera: true if the chain must run on
  // this frame although the lights did not change (a new operator streamed in).
  virtual bool prepare(const camera::CameraPose& camera) { return false; }
  virtual VkDeviceSize bytes() const = 0;  // GPU memory of its resources
};

}  // namespace bounce::passes
