#include <GLFW/glfw3.h>

#include <cmath>
#include <cstdio>

#include "apps/common/clock.h"
#include "apps/walkthrough/frame_loop.h"
#include "engine/camera/fly_camera.h"
#include "engine/camera/scene_view.h"

namespace bounce::walkthrough {
namespace {

int g_lightStep = 0;  // window keys L / Shift+L

// The lights moved `step` steps (window keys): point, spot and area lights along x by 5 % of
// the scene's diagonal per step, directional lights turned 10 degrees about the vertical.
std::vector<scene::Light> movedLights(std::vector<scene::Light> lights, int step, const scene::Bounds& bounds) {
  for (scene::Light& l : lights) {
    if (l.type == scene::LightType::Directional) {
      const float a = glm::radians(10.0f * float(step)), c = std::cos(a), s = std::sin(a);
      const glm::vec3 d = l.direction;
      l.direction = glm::vec3(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
    } else {
      l.position.x += 0.05f * bounds.diagonal() * float(step);
    }
  }
  return lights;
}

// Keys that act once per press: Esc, I (indirect light), L (lights), + and - (exposure).
void installKeys(GLFWwindow* w, passes::FrameParams* params) {
  glfwSetWindowUserPointer(w, params);
  glfwSetKeyCallback(w, [](GLFWwindow* w, int key, int, int action, int mods) {
    auto* p = static_cast<passes::FrameParams*>(glfwGetWindowUserPointer(w));
    if (action != GLFW_PRESS) return;
    if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(w, GLFW_TRUE);
    if (key == GLFW_KEY_I) p->indirect = !p->indirect;
    if (key == GLFW_KEY_L) g_lightStep += (mods & GLFW_MOD_SHIFT) ? -1 : 1;
    if (key == GLFW_KEY_EQUAL || key == GLFW_KEY_KP_ADD) p->exposureEV += 0.5f;
    if (key == GLFW_KEY_MINUS || key == GLFW_KEY_KP_SUBTRACT) p->exposureEV -= 0.5f;
  });
}

// The fly camera's input: W A S D Q E and Shift held, the mouse moved with the right button down.
class FlyControls {
 public:
  FlyControls(GLFWwindow* w, const camera::CameraPose& start, float sceneSize) : w_(w), fly_(start, sceneSize) {}

  camera::CameraPose update(double dt) {
    camera::FlyInput in;
    in.forward = held(GLFW_KEY_W);
    in.back = held(GLFW_KEY_S);
    in.left = held(GLFW_KEY_A);
    in.right = held(GLFW_KEY_D);
    in.down = held(GLFW_KEY_Q);
    in.up = held(GLFW_KEY_E);
    in.fast = held(GLFW_KEY_LEFT_SHIFT);
    double x, y;
    glfwGetCursorPos(w_, &x, &y);
    const bool rmb = glfwGetMouseButton(w_, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
    if (rmb && looking_) {
      in.lookDx = x - lastX_;
      in.lookDy = y - lastY_;
    }
    looking_ = rmb;
    lastX_ = x;
    lastY_ = y;
    fly_.update(dt, in);
    return fly_.pose();
  }

 private:
  bool held(int key) const { return glfwGetKey(w_, key) == GLFW_PRESS; }

  GLFWwindow* w_;
  camera::FlyCamera fly_;
  double lastX_ = 0, lastY_ = 0;
  bool looking_ = false;
};

// --test-window-events: a resize at frame 3, a minimise at 6 and the restore at 7.
void testWindowEvents(vk::Window& window, uint64_t frame, VkExtent2D extent) {
  if (frame == 3) glfwSetWindowSize(window.handle(), int(extent.width) + 120, int(extent.height) + 90);
  if (frame == 6) glfwIconifyWindow(window.handle());
  if (frame == 7) glfwRestoreWindow(window.handle());
  if (frame == 3 || frame == 6 || frame == 7) window.pollEvents();
}

void showFrameTime(FrameLoop& loop, vk::Window& window, double dt) {
  double gpu = 0;
  for (const auto& t : loop.renderer.timings()) gpu = std::max(gpu, t.startMs + t.durationMs);
  char title[256];
  std::snprintf(title, sizeof title, "bounce - %s - %.1f ms/frame, GPU %.2f ms - indirect %s (I)",
                loop.scenePath.filename().string().c_str(), dt * 1000.0, gpu, loop.params.indirect ? "on" : "off");
  window.setTitle(title);
}

}  // namespace

void renderWindow(FrameLoop& loop, const vk::Context& ctx, vk::Window& window) {
  const Options& o = loop.o;
  passes::FrameParams& params = loop.params;
  vk::Swapchain swapchain(ctx, window);
  FlyControls fly(window.handle(), params.camera, loop.scene.bounds.diagonal());
  installKeys(window.handle(), &params);
  double lastTime = glfwGetTime(), titleTime = 0;
  const uint64_t frames = o.frames.value_or(~0ull);
  for (uint64_t frame = 0; frame < frames && !window.shouldClose() && !loop.interrupted; ++frame) {
    window.pollEvents();
    if (o.testWindowEvents) testWindowEvents(window, frame, loop.extent);
    window.waitWhileMinimised();
    const double now = glfwGetTime();
    const double dt = now - lastTime;
    lastTime = now;
    if (loop.path) {
      const uint64_t count = o.frames.value_or(600);
      params.camera = loop.path->evaluateAtFrame(frame % count, count);
      params.lights = camera::lightsAt(loop.baseLights, loop.path, loop.path->timeAtFrame(frame % count, count));
    } else {
      params.camera = fly.update(dt);
      params.lights = movedLights(loop.baseLights, g_lightStep, loop.scene.bounds);
    }
    const double cpuStart = cli::nowMs();
    if (!loop.renderer.renderToSwapchain(params, swapchain)) swapchain.recreate();
    recordProfile(loop, frame, cpuStart);
    if (now - titleTime > 0.5) {
      showFrameTime(loop, window, dt);
      titleTime = now;
    }
  }
}

}  // namespace bounce::walkthrough
