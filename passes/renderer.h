#pragma once
// The standard bounce frame, built from the passes as a host engine would build it:
//   [shadow maps, when lights changed] -> [GI] -> forward -> display -> [readback | present]
// GI (given a bake) runs on frames whose lights changed; the temporal method also on the
// RadiosityPasses::settleFrames() frames after a change, then stops until the next one.
// The graph is rebuilt every frame; passes a frame does not need are not declared (shadow
// maps for unchanged lights) or culled by the graph (a pass with no consumer).
// One frame in flight: each frame waits for the previous one's fence, which keeps uniform
// uploads and timestamp reads simple. A host engine with its own frame graph uses the
// passes directly (docs/integrating.md).
#include <memory>
#include <optional>
#include <vector>

#include "engine/camera/camera_path.h"
#include "engine/camera/camera_pose.h"
#include "engine/image/image.h"
#include "engine/render/gpu_scene.h"
#include "framegraph/pool.h"
#include "framegraph/timer.h"
#include "passes/display.h"
#include "passes/forward.h"
#include "passes/radiosity/radiosity.h"
#include "passes/shadow_maps.h"

namespace bounce::vk {
class Swapchain;
}

namespace bounce::passes {

struct RendererSettings {
  ShadowSettings shadows;
  std::string view = "Standard";  // OpenColorIO view
  RadiosityOptions gi;             // used when the renderer is given a bake
};

struct FrameParams {
  camera::CameraPose camera;
  std::vector<scene::Light> lights;  // this frame's lights (may move)
  bool indirect = true;              // add the GI passes' indirect light
  bool forceGi = false;              // run the GI passes even if the lights did not change (benchmarks;
                                     // the temporal method then keeps blending with a = 1 - w)
  float exposureEV = 0.0f;
};

struct FrameImages {
  image::ImageRGBA8 display;  // what the screen shows (display-encoded)
  image::ImageRGBA32F hdr;    // scene-linear radiance (filled when requested)
};

class Renderer {
 public:
  // `scene` is what forward shading draws: with a bake, its render mesh (bake::renderSceneFor).
  // Without a bake there is no GI (indirect light stays zero).
  Renderer(const vk::Context& ctx, const scene::Scene& scene, const RendererSettings& settings = {},
           const bake::Bake* bake = nullptr);
  // With a GI chain of another method (the local matrix: passes/local_matrix/), made for
  // `scene`'s vertices; null: no GI.
  Renderer(const vk::Context& ctx, const scene::Scene& scene, const RendererSettings& settings,
           std::unique_ptr<GiChain> gi);
  ~Renderer();

  // Offscreen frame of `extent`; reads the display image back (and the HDR image if asked).
  FrameImages renderOffscreen(const FrameParams& params, VkExtent2D extent, bool readHdr);
  // Renders into the swapchain and presents; false if the swapchain must be recreated.
  bool renderToSwapchain(const FrameParams& params, vk::Swapchain& swapchain);

  // Of the last frame (after its fence).
  const std::vector<fg::PassTiming>& timings() const { return timings_; }
  const fg::CompiledGraph& plan() const { return plan_; }
  const std::string& graphviz() const { return graphviz_; }
  bool timestampsSupported() const { return timer_.supported(); }
  const render::GpuScene& gpuScene() const { return gpuScene_; }
  // Indirect irradiance per scene vertex (vec4, rgb), read by forward shading; the GI
  // passes (and tests) write it. Zero until then.
  vk::Buffer& indirectIrradiance() { return indirect_; }
  // The GI passes, when the renderer was given a bake (else null).
  RadiosityPasses* radiosity() { return dynamic_cast<RadiosityPasses*>(gi_.get()); }
  const RadiosityPasses* radiosity() const { return dynamic_cast<const RadiosityPasses*>(gi_.get()); }
  GiChain* gi() { return gi_.get(); }  // whichever method, or null

 private:
  struct Built {
    fg::ImageHandle hdr, target;
  };
  Built buildFrame(fg::Graph& graph, const FrameParams& params, VkExtent2D extent, fg::ImageHandle target,
                   VkFormat targetFormat);
  void submit(fg::Graph& graph, VkSemaphore wait, VkSemaphore signal);

  const vk::Context& ctx_;
  render::GpuScene gpuScene_;
  ShadowSettings shadowSettings_;
  ShadowMaps shadows_;
  ForwardPass forward_;
  DisplayPass display_;
  fg::ResourcePool pool_;
  fg::GpuTimer timer_;
  fg::DebugLabels labels_;
  vk::Buffer indirect_;  // per-vertex indirect irradiance; zero until a GI method writes it
  std::unique_ptr<vk::Buffer> readbackLdr_, readbackHdr_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkSemaphore acquired_ = VK_NULL_HANDLE;
  std::unique_ptr<GiChain> gi_;
  std::optional<std::vector<scene::Light>> lastLights_, giLights_;
  uint32_t giFramesSinceChange_ = 0;  // GI frames run since its inputs last changed
  bool indirectImported_ = false;  // imported before: its last access was the forward pass
  fg::CompiledGraph plan_;
  std::string graphviz_;
  std::vector<fg::PassTiming> timings_;
};

}  // namespace bounce::passes
