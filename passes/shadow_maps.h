#pragma once
// Shadow-map node: depth maps for the scene's lights - a cube map per point and area light
// (six 90-degree faces from the light's centre), one 2D map per spot (perspective) and
// directional light (orthographic, fitted to the scene bounds). The maps persist across
// frames and the node is only added to the graph when the lights changed, so a static scene
// renders its shadows once.
#include <vector>

#include "engine/render/gpu_scene.h"
#include "engine/vk/pipeline.h"
#include "framegraph/graph.h"
#include "shaders/shared.h"

namespace bounce::passes {

struct ShadowSettings {
  uint32_t cubeSize = 1024;  // texels per cube face
  uint32_t mapSize = 2048;   // texels per 2D map side
};

// The lights as the shaders see them, with each light's shadow slot and matrices.
struct LightSetup {
  std::vector<gpu::GpuLight> lights;
  std::vector<glm::mat4> cubeFaceViewProj;  // 6 per cube, face order +X -X +Y -Y +Z -Z
  std::vector<glm::mat4> mapViewProj;       // 1 per 2D map
  uint32_t cubeCount = 0, mapCount = 0;
};

// Packs up to BOUNCE_MAX_LIGHTS lights (throws bounce::Error naming the scene beyond that).
LightSetup setupLights(const std::vector<scene::Light>& lights, const scene::Bounds& bounds,
                       const ShadowSettings& settings);

struct ShadowMapsOutput {
  fg::ImageHandle cubes;  // D32 cube array, 6 layers per cube light (at least one cube)
  fg::ImageHandle maps;   // D32 2D array, one layer per 2D light (at least one layer)
};

class ShadowMaps {
 public:
  ShadowMaps(const vk::Context& ctx, const render::GpuScene& scene, const ShadowSettings& settings);
  ~ShadowMaps();

  // Imports the maps; adds the "shadow maps" pass when `render` (lights changed or first use).
  ShadowMapsOutput addToGraph(fg::Graph& graph, const LightSetup& lights, bool render);

  VkDeviceSize bytes() const;

 private:
  void ensureImages(const LightSetup& lights);

  const vk::Context& ctx_;
  const render::GpuScene& scene_;
  ShadowSettings settings_;
  vk::Pipeline opaque_, masked_;
  vk::Image cubes_, maps_;
  std::vector<VkImageView> cubeLayerViews_, mapLayerViews_;
  uint32_t cubeLayers_ = 0, mapLayers_ = 0, cubeSize_ = 0, mapSize_ = 0;
  bool everRendered_ = false;
};

}  // namespace bounce::passes
