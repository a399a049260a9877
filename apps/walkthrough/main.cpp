// walkthrough: renders a scene through bounce's frame graph, in a window or headless, along
// a camera path or under a fly camera, and profiles every pass on the GPU.
#include <GLFW/glfw3.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <csignal>
#include <cstdio>
#include <fstream>

#include "apps/common/app_main.h"
#include "apps/common/progress_bar.h"
#include "apps/walkthrough/options.h"
#include "engine/camera/scene_view.h"
#include "engine/bake/bake_scene.h"
#include "engine/camera/camera_path_file.h"
#include "engine/camera/fly_camera.h"
#include "engine/error.h"
#include "engine/image/image_io.h"
#include "engine/profile/profiler.h"
#include "engine/scene/scene.h"
#include "engine/vk/context.h"
#include "engine/vk/window.h"
#include "passes/renderer.h"

using namespace bounce;

namespace {

std::atomic<bool> g_interrupted{false};
void onSignal(int) { g_interrupted = true; }

int g_lightStep = 0;  // window keys L / Shift+L

// The lights moved `step` steps (window keys): point, spot and area lights along x by 5 % of
// the scene's diagonal per step, directional lights turned 10 degrees about the vertical.
std::vector<scene::Light> movedLights(std::vector<scene::Light> lights, int step, const scene::Bounds& bounds) {
  for (scene::Light& l : lights) {
    if (l.type == scene::LightType::Directional) {
      const float a = glm::radians(10.0f * float(step)), c = std::cos(a), s = std::sin(a);
      l.direction = glm::vec3(c * l.direction.x + s * l.direction.z, l.direction.y, -s * l.direction.x + c * l.direction.z);
    } else {
      l.position.x += 0.05f * bounds.diagonal() * float(step);
    }
  }
  return lights;
}

double nowMs() {
  using namespace std::chrono;
  return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

void recordProfile(profile::Profiler& profiler, uint64_t frame, double cpuStart,
                   const std::vector<fg::PassTiming>& timings) {
  profiler.beginFrame(frame, cpuStart);
  double end = 0;
  for (const fg::PassTiming& t : timings) {
    profiler.addPass(t.name, t.startMs, t.durationMs);
    end = std::max(end, t.startMs + t.durationMs);
  }
  profiler.endFrame(end);
}

int run(const walkthrough::Options& o) {
  if (o.listDevices) {
    for (const vk::DeviceInfo& d : vk::Context::listDevices())
      std::printf("%u: %s (Vulkan %u.%u)\n", d.index, d.name.c_str(), VK_API_VERSION_MAJOR(d.apiVersion),
                  VK_API_VERSION_MINOR(d.apiVersion));
    return 0;
  }
  const std::filesystem::path scenePath = o.scene.empty() ? scene::builtinCornellBoxPath() : o.scene;
  const double loadStart = nowMs();
  const scene::Scene scene = scene::loadScene(scenePath);
  std::printf("scene %s: %zu triangles, %zu materials, %zu lights (%.0f ms)\n", scenePath.string().c_str(),
              scene.triangleCount(), scene.materials.size(), scene.lights.size(), nowMs() - loadStart);

  std::signal(SIGINT, onSignal);
  std::unique_ptr<camera::CameraPath> path;
  if (!o.cameraPath.empty()) path = std::make_unique<camera::CameraPath>(camera::loadCameraPath(o.cameraPath));

  uint32_t width = o.width.value_or(1280), height = o.height.value_or(720);
  if (!o.width && !scene.cameras.empty() && std::abs(scene.cameras.front().aspect - 1.0f) < 1e-3f)
    width = height = 768;

  std::unique_ptr<vk::Window> window;
  vk::ContextOptions copts;
  copts.validation = o.validation;
  copts.deviceIndex = o.device;
  if (!o.headless) {
    window = std::make_unique<vk::Window>(width, height, "bounce");
    copts.instanceExtensions = vk::Window::requiredInstanceExtensions();
    copts.swapchain = true;
  }
  vk::Context ctx(copts);
  std::printf("device: %s\n", ctx.deviceDescription().c_str());

  passes::RendererSettings settings;
  settings.view = o.view;
  settings.shadows.cubeSize = o.shadowCubeSize;  // the other shadow settings keep their defaults
  settings.shadows.mapSize = o.shadowMapSize;
  const bool iterative = o.gi == "iterative" || o.gi == "iterative-sparse";
  settings.gi.method = iterative            ? passes::GiMethod::Iterative
                      : o.gi == "temporal" ? passes::GiMethod::Temporal
                                           : passes::GiMethod::MultiBounce;
  settings.gi.iterativeBounces = o.iterativeBounces;
  settings.gi.iterativeSparse = o.gi == "iterative-sparse";
  settings.gi.temporal.samples = o.samples;
  settings.gi.temporal.blend = o.blend;
  std::optional<bake::Bake> baked;
  scene::Scene renderScene;
  if (o.gi != "off") {
    const bake::BakeParams& bp = o.bakeParams;
    const std::filesystem::path file =
        o.bakeFile.empty() ? std::filesystem::path("bake") / (scenePath.stem().string() + ".bounce-bake") : o.bakeFile;
    const double bakeStart = nowMs();
    cli::ProgressBar bar(stderr);
    bake::Progress progress;
    progress.cancel = &g_interrupted;
    progress.report = [&bar](const std::string& stage, double f) { bar.report(stage, f); };
    baked = bake::loadOrBake(file, scene, bp, &renderScene, progress, nullptr, o.rebake);
    bar.finish();
    if (o.gi == "auto") {
      const passes::GiChoice c = passes::chooseGi(*baked);
      settings.gi.method = c.method;
      settings.gi.iterativeSparse = c.iterativeSparse;
      if (c.iterativeSparse) settings.gi.iterativeBounces = c.iterativeBounces;
      if (c.sparseBytes)
        std::printf("gi auto: %s (per frame: the matrix %.2f MB, F's non-zeros %.2f MB over %d bounces)\n",
                    c.iterativeSparse ? "iterative-sparse" : "multibounce", double(c.gatherBytes) / 1e6,
                    double(c.sparseBytes) / 1e6, bp.bounces);
    }
    std::printf("gi: %zu patches, %s, %.0f ms to load or bake\n", baked->patches.size(),
                settings.gi.method == passes::GiMethod::Iterative
                    ? (std::string(settings.gi.iterativeSparse ? "iterative-sparse" : "iterative") + ", " +
                       std::to_string(settings.gi.iterativeBounces) + " bounces per frame").c_str()
                : settings.gi.method == passes::GiMethod::Temporal
                    ? ("temporal, " + std::to_string(o.samples) + " samples per patch, blend " +
                       std::to_string(o.blend).substr(0, 5) + ", " + bake::bouncesName(bp.bounces) + " bounces, " +
                       bake::compressionName(bp.compression)).c_str()
                    : ("multi-bounce matrix, " + bake::bouncesName(bp.bounces) + " bounces, " + bake::compressionName(bp.compression)).c_str(),
                nowMs() - bakeStart);
  }
  passes::Renderer renderer(ctx, baked ? renderScene : scene, settings, baked ? &*baked : nullptr);
  if (!renderer.timestampsSupported()) std::fprintf(stderr, "warning: this queue has no GPU timestamps\n");
  if (const passes::RadiosityPasses* gi = renderer.radiosity(); gi && gi->temporal())
    std::printf("gi: alias tables %.2f MB, compressed matrix %.2f MB; settles in %u frames\n",
                double(gi->temporal()->tableBytes()) / 1e6,
                double(bake::storedBytes(baked->matrix, baked->formFactors)) / 1e6,
                gi->settleFrames());

  passes::FrameParams params;
  params.camera = camera::initialCamera(scene);
  params.indirect = o.indirect;
  params.exposureEV = o.exposure;
  const std::vector<scene::Light> baseLights = camera::initialLights(scene);
  profile::Profiler profiler;

  passes::FrameImages images;
  uint64_t frame = 0;
  if (o.headless) {
    const uint64_t frames = o.frames.value_or(8);
    for (; frame < frames && !g_interrupted; ++frame) {
      const double t = path ? path->timeAtFrame(frame, frames) : 0.0;
      if (path) params.camera = path->evaluateAtFrame(frame, frames);
      params.lights = camera::lightsAt(baseLights, path.get(), t);
      const double cpuStart = nowMs();
      images = renderer.renderOffscreen(params, {width, height}, /*readHdr=*/frame + 1 == frames);
      recordProfile(profiler, frame, cpuStart, renderer.timings());
      std::fprintf(stderr, "\rframe %llu/%llu", (unsigned long long)(frame + 1), (unsigned long long)frames);
    }
    std::fprintf(stderr, "\n");
    if (g_interrupted) std::fprintf(stderr, "interrupted after %llu frames\n", (unsigned long long)frame);
    if (frame > 0) {
      if (images.hdr.width == 0) images = renderer.renderOffscreen(params, {width, height}, true);
      std::filesystem::create_directories(o.outDir);
      image::writePng(o.outDir / "walkthrough.png", images.display);
      image::writeHdr(o.outDir / ("walkthrough." + o.hdrFormat), images.hdr);
      std::printf("wrote %s and walkthrough.%s\n", (o.outDir / "walkthrough.png").string().c_str(),
                  o.hdrFormat.c_str());
    }
  } else {
    vk::Swapchain swapchain(ctx, *window);
    camera::FlyCamera fly(params.camera, scene.bounds.diagonal());
    double lastTime = glfwGetTime(), lastX = 0, lastY = 0, titleTime = 0;
    bool looking = false;
    glfwSetWindowUserPointer(window->handle(), &params);
    glfwSetKeyCallback(window->handle(), [](GLFWwindow* w, int key, int, int action, int mods) {
      auto* p = static_cast<passes::FrameParams*>(glfwGetWindowUserPointer(w));
      if (action != GLFW_PRESS) return;
      if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(w, GLFW_TRUE);
      if (key == GLFW_KEY_I) p->indirect = !p->indirect;
      if (key == GLFW_KEY_L) g_lightStep += (mods & GLFW_MOD_SHIFT) ? -1 : 1;
      if (key == GLFW_KEY_EQUAL || key == GLFW_KEY_KP_ADD) p->exposureEV += 0.5f;
      if (key == GLFW_KEY_MINUS || key == GLFW_KEY_KP_SUBTRACT) p->exposureEV -= 0.5f;
    });
    const uint64_t frames = o.frames.value_or(~0ull);
    for (; frame < frames && !window->shouldClose() && !g_interrupted; ++frame) {
      window->pollEvents();
      if (o.testWindowEvents) {
        if (frame == 3) glfwSetWindowSize(window->handle(), int(width) + 120, int(height) + 90);
        if (frame == 6) glfwIconifyWindow(window->handle());
        if (frame == 7) glfwRestoreWindow(window->handle());
        if (frame == 3 || frame == 6 || frame == 7) window->pollEvents();
      }
      window->waitWhileMinimised();
      const double now = glfwGetTime();
      const double dt = now - lastTime;
      lastTime = now;
      if (path) {
        const uint64_t count = o.frames.value_or(600);
        params.camera = path->evaluateAtFrame(frame % count, count);
        params.lights = camera::lightsAt(baseLights, path.get(), path->timeAtFrame(frame % count, count));
      } else {
        GLFWwindow* w = window->handle();
        camera::FlyInput in;
        in.forward = glfwGetKey(w, GLFW_KEY_W) == GLFW_PRESS;
        in.back = glfwGetKey(w, GLFW_KEY_S) == GLFW_PRESS;
        in.left = glfwGetKey(w, GLFW_KEY_A) == GLFW_PRESS;
        in.right = glfwGetKey(w, GLFW_KEY_D) == GLFW_PRESS;
        in.down = glfwGetKey(w, GLFW_KEY_Q) == GLFW_PRESS;
        in.up = glfwGetKey(w, GLFW_KEY_E) == GLFW_PRESS;
        in.fast = glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS;
        double x, y;
        glfwGetCursorPos(w, &x, &y);
        const bool rmb = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
        if (rmb && looking) {
          in.lookDx = x - lastX;
          in.lookDy = y - lastY;
        }
        looking = rmb;
        lastX = x;
        lastY = y;
        fly.update(dt, in);
        params.camera = fly.pose();
        params.lights = movedLights(baseLights, g_lightStep, scene.bounds);
      }
      const double cpuStart = nowMs();
      if (!renderer.renderToSwapchain(params, swapchain)) swapchain.recreate();
      recordProfile(profiler, frame, cpuStart, renderer.timings());
      if (now - titleTime > 0.5) {
        double gpu = 0;
        for (const auto& t : renderer.timings()) gpu = std::max(gpu, t.startMs + t.durationMs);
        char title[256];
        std::snprintf(title, sizeof title, "bounce - %s - %.1f ms/frame, GPU %.2f ms - indirect %s (I)",
                      scenePath.filename().string().c_str(), dt * 1000.0, gpu, params.indirect ? "on" : "off");
        window->setTitle(title);
        titleTime = now;
      }
    }
  }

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
  if (ctx.validationMessageCount() > 0) {
    std::fprintf(stderr, "%zu Vulkan validation messages\n", ctx.validationMessageCount());
    return 3;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const cli::App app{"walkthrough", walkthrough::usage(),
                     "\nwalkthrough: interrupted while baking: no bake written (an existing file is untouched)"};
  return cli::appMain(app, argc, argv, walkthrough::parseOptions, run);
}
