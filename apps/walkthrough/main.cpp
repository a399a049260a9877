// walkthrough: renders a scene through bounce's frame graph, in a window or headless, along
// a camera path or under a fly camera, and profiles every pass on the GPU.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>

#include "apps/common/app_main.h"
#include "apps/common/clock.h"
#include "apps/walkthrough/frame_loop.h"
#include "apps/walkthrough/gi_setup.h"
#include "apps/walkthrough/options.h"
#include "engine/camera/camera_path_file.h"
#include "engine/camera/scene_view.h"
#include "engine/error.h"
#include "engine/profile/profiler.h"
#include "engine/scene/scene.h"
#include "engine/vk/context.h"
#include "engine/vk/window.h"
#include "passes/renderer.h"

using namespace bounce;
using walkthrough::Options;

namespace {

std::atomic<bool> g_interrupted{false};
void onSignal(int) { g_interrupted = true; }

constexpr int kExitValidationMessages = 3;

int listDevices() {
  for (const vk::DeviceInfo& d : vk::Context::listDevices())
    std::printf("%u: %s (Vulkan %u.%u)\n", d.index, d.name.c_str(), VK_API_VERSION_MAJOR(d.apiVersion),
                VK_API_VERSION_MINOR(d.apiVersion));
  return cli::kExitOk;
}

scene::Scene loadScene(const std::filesystem::path& scenePath) {
  const double loadStart = cli::nowMs();
  scene::Scene scene = scene::loadScene(scenePath);
  std::printf("scene %s: %zu triangles, %zu materials, %zu lights (%.0f ms)\n", scenePath.string().c_str(),
              scene.triangleCount(), scene.materials.size(), scene.lights.size(), cli::nowMs() - loadStart);
  return scene;
}

// --size, else 1280x720, or 768x768 for a scene whose first camera is square.
VkExtent2D imageExtent(const Options& o, const scene::Scene& scene) {
  VkExtent2D extent{o.width.value_or(1280), o.height.value_or(720)};
  if (!o.width && !scene.cameras.empty() && std::abs(scene.cameras.front().aspect - 1.0f) < 1e-3f)
    extent = {768, 768};
  return extent;
}

passes::RendererSettings rendererSettings(const Options& o, const passes::RadiosityOptions& gi) {
  passes::RendererSettings settings;
  settings.view = o.view;
  settings.shadows.cubeSize = o.shadowCubeSize;  // the other shadow settings keep their defaults
  settings.shadows.mapSize = o.shadowMapSize;
  settings.gi = gi;
  return settings;
}

// The graph dump, the profile and its per-pass table, after the last frame.
void writeReports(const Options& o, const passes::Renderer& renderer, const profile::Profiler& profiler) {
  if (!o.graphDot.empty()) {
    std::ofstream dot(o.graphDot);
    if (!dot) throw Error(o.graphDot.string() + ": cannot write the graph dump");
    dot << renderer.graphviz();
  }
  if (!o.profile.empty()) {
    profiler.writeChromeTrace(o.profile);
    std::printf("wrote profile %s\n", o.profile.string().c_str());
  }
  std::printf("%s", profiler.summaryTable().c_str());
}

int run(const Options& o) {
  if (o.listDevices) return listDevices();
  const std::filesystem::path scenePath = o.scene.empty() ? scene::builtinCornellBoxPath() : o.scene;
  const scene::Scene scene = loadScene(scenePath);

  std::signal(SIGINT, onSignal);
  std::unique_ptr<camera::CameraPath> path;
  if (!o.cameraPath.empty()) path = std::make_unique<camera::CameraPath>(camera::loadCameraPath(o.cameraPath));
  const VkExtent2D extent = imageExtent(o, scene);

  std::unique_ptr<vk::Window> window;
  vk::ContextOptions copts;
  copts.validation = o.validation;
  copts.deviceIndex = o.device;
  if (!o.headless) {
    window = std::make_unique<vk::Window>(extent.width, extent.height, "bounce");
    copts.instanceExtensions = vk::Window::requiredInstanceExtensions();
    copts.swapchain = true;
  }
  vk::Context ctx(copts);
  std::printf("device: %s\n", ctx.deviceDescription().c_str());

  const walkthrough::GiSetup gi = walkthrough::setUpGi(o, scene, scenePath, &g_interrupted);
  const std::unique_ptr<passes::Renderer> owned =
      walkthrough::makeRenderer(ctx, scene, gi, rendererSettings(o, gi.options), o);
  passes::Renderer& renderer = *owned;
  if (!renderer.timestampsSupported()) std::fprintf(stderr, "warning: this queue has no GPU timestamps\n");
  walkthrough::describeTemporal(renderer, gi);

  profile::Profiler profiler;
  walkthrough::FrameLoop loop{o, scene, scenePath, path.get(), extent, renderer, profiler, g_interrupted,
                              camera::initialLights(scene)};
  loop.params.camera = camera::initialCamera(scene);
  loop.params.indirect = o.indirect;
  loop.params.exposureEV = o.exposure;
  if (o.headless) walkthrough::renderHeadless(loop);
  else walkthrough::renderWindow(loop, ctx, *window);

  writeReports(o, renderer, profiler);
  if (ctx.validationMessageCount() > 0) {
    std::fprintf(stderr, "%zu Vulkan validation messages\n", ctx.validationMessageCount());
    return kExitValidationMessages;
  }
  return cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  const cli::App app{"walkthrough", walkthrough::usage(),
                     "\nwalkthrough: interrupted while baking: no bake written (an existing file is untouched)"};
  return cli::appMain(app, argc, argv, walkthrough::parseOptions, run);
}
