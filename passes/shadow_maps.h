#pragma once
// Shadow-map node: depth maps for the scene's lights - a cube map per point light (six
// 90-degree faces from the light), ShadowSettings::areaSamples cube maps per area light (from
// stratified points on its quad, so that shading can average the visibility of the light's
// points: soft shadows with the penumbrae a path tracer gives), one 2D map per spot
// (perspective) and directional light (orthographic, fitted to the scene's bounds as the light
// sees them). The maps persist across frames and the node is only added to the graph when the
// lights changed, so a static scene renders its shadows once.
#include <vector>

#include "engine/render/gpu_scene.h"
#include "engine/vk/pipeline.h"
#include "framegraph/graph.h"
#include "shaders/shared.h"

namespace bounce::passes {

struct ShadowSettings {
  uint32_t cubeSize = 1024;  // texels per cube face (of every cube: point and area lights)
  // Texels per 2D map side. A directional light's map covers the whole scene (it persists
  // while the camera moves): Sponza's 37 m need 4096 (9 mm texels) for its shadows to agree
  // with the path tracer (display SSIM of the direct image 0.96 at 2048, 0.986 at 4096).
  uint32_t mapSize = 4096;
  // Points per area light with a cube map each: a power of two, 1..kMaxAreaSamples; 1 is the
  // light's centre only (hard shadows).
  uint32_t areaSamples = 16;
  // Texels per cube face instead of cubeSize (if smaller) when an area light has several
  // samples: each sample's edge is one of many steps of a penumbra, so a coarse map loses
  // nothing visible (the Cornell Box: the same SSIM against the path tracer at 128 to 1024),
  // and 16 cubes of 256^2 cost the memory of one of 1024^2. Point lights in the same scene get
  // these faces too (one cube array).
  uint32_t areaCubeSize = 256;
};

inline constexpr uint32_t kMaxAreaSamples = 64;
inline constexpr uint32_t kMaxShadowCubeMaps = 64;  // cube maps in all (6 array layers each)

// Point k of an area light's n shadow samples (n a power of two) in [-1, 1]^2 (the point is
// centre + s extentU + t extentV): a Hammersley set at the centres of its strata, so every
// power-of-two grid of n cells, including 1 x n and n x 1, holds one point - an edge of any
// orientation sweeps over n distinct points and its penumbra gets n steps. n = 1: the centre.
// shaders/direct_light.glsl computes the same points.
glm::vec2 areaShadowSample(uint32_t k, uint32_t n);

// The lights as the shaders see them, with each light's shadow slot and matrices.
struct LightSetup {
  std::vector<gpu::GpuLight> lights;
  std::vector<glm::mat4> cubeFaceViewProj;  // 6 per cube, face order +X -X +Y -Y +Z -Z
  // Per cube face: false where the face sees only what lies behind a one-sided area light
  // (it receives none of its light, so its shadows are never looked up): cleared, not drawn.
  std::vector<bool> cubeFaceDrawn;
  std::vector<glm::mat4> mapViewProj;       // 1 per 2D map
  uint32_t cubeCount = 0, mapCount = 0;
  uint32_t cubeSize = 0;  // texels per cube face (ShadowSettings::cubeSize or areaCubeSize)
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
