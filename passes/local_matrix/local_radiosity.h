#pragma once
// The local-matrix GI of a scene far larger than one matrix, as one GiChain (docs/radiosity.md,
// "The local matrix"): gi inject (B0 of every patch of the scene) -> [gi local stream] ->
// gi local emission -> gi local gather -> gi local irradiance -> [gi local far clusters ->
// gi local far irradiance] -> gi spread.
// A local::LocalStreamer keeps the local set and its exact operator on a worker thread from
// the camera of each frame; prepare() hands it the camera and stages a newer operator when
// one was published (the frame never waits for it); the chain then runs on that frame.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/patches.h"
#include "engine/local/local_streamer.h"
#include "passes/gi_chain.h"
#include "passes/local_matrix/local_gather.h"

namespace bounce::passes {

class InjectPass;
class SpreadPass;
class FarFieldPass;

struct LocalGiOptions {
  local::StreamerOptions streamer;  // the set's budget, swaps per update, drift bound
  bool boundary = true;             // the light from outside the set (docs/radiosity.md)
  uint32_t farCluster = 128;        // patches per cluster of the far field; 0: no far field
  uint32_t farBounces = 3;          // far-field bounces per GI frame (FarFieldPass)
  bool halfResolvent = true;        // R - I in half precision on the GPU (LocalGather)
  uint64_t maxBindingBytes = 0;     // as RadiosityOptions::maxBindingBytes
};

class LocalRadiosity : public GiChain {
 public:
  // patches: every patch of the scene with its injection samples and the render vertices'
  // weights (the store's, or a bake's); rows: their form-factor rows. Throws bounce::Error for
  // sizes that disagree with renderVertexCount or bad options.
  LocalRadiosity(const vk::Context& ctx, const bake::PatchSet& patches, uint32_t renderVertexCount,
                 local::RowSource rows, const LocalGiOptions& options);
  ~LocalRadiosity() override;

  bool prepare(const camera::CameraPose& camera) override;
  fg::BufferHandle addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame, const ShadowMapsOutput& shadows,
                              fg::BufferHandle vertexIndirect) override;
  VkDeviceSize bytes() const override;

  local::LocalStreamer& streamer() { return *streamer_; }
  // The operator the GPU holds (null before the first), and how long the last prepare() took
  // on the frame thread (it never waits for the worker: this is its bookkeeping).
  const std::shared_ptr<const local::LocalSnapshot>& inUse() const { return inUse_; }
  double lastPrepareMs() const { return lastPrepareMs_; }
  // The first problem a snapshot had on its way to the GPU, or the streamer's; the last good
  // operator stays in use.
  std::optional<std::string> error() const { return error_ ? error_ : streamer_->error(); }
  const LocalGather& gather() const { return *gather_; }
  std::vector<glm::vec3> readPrimary() const;     // B0 per scene patch, of the last GI frame
  std::vector<glm::vec3> readIrradiance() const;  // H per scene patch

 private:
  uint32_t n_ = 0;
  LocalGiOptions options_;
  bool uniformH_ = false;
  vk::Buffer patches_, primary_, irradiance_;
  std::unique_ptr<InjectPass> inject_;
  std::unique_ptr<LocalGather> gather_;
  std::unique_ptr<SpreadPass> spread_;
  std::unique_ptr<FarFieldPass> far_;
  std::unique_ptr<local::LocalStreamer> streamer_;
  std::shared_ptr<const local::LocalSnapshot> inUse_, filling_;
  double lastPrepareMs_ = 0;
  std::optional<std::string> error_;
};

}  // namespace bounce::passes
