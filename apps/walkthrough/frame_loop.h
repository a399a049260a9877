#pragma once
// The walkthrough's frames: headless (a fixed number of frames, the last one written as
// images) or in a window (fly camera or camera path, until closed), each frame's pass times
// recorded in the profiler.
#include <atomic>
#include <filesystem>
#include <vector>

#include "apps/walkthrough/options.h"
#include "engine/camera/camera_path.h"
#include "engine/profile/profiler.h"
#include "engine/scene/scene.h"
#include "engine/vk/context.h"
#include "engine/vk/window.h"
#include "passes/renderer.h"

namespace bounce::walkthrough {

struct FrameLoop {
  const Options& o;
  const scene::Scene& scene;
  const std::filesystem::path& scenePath;
  const camera::CameraPath* path;  // null: the scene's camera (headless) or the fly camera
  VkExtent2D extent;
  passes::Renderer& renderer;
  profile::Profiler& profiler;
  const std::atomic<bool>& interrupted;  // Ctrl-C: stop after this frame
  std::vector<scene::Light> baseLights;  // the scene's lights before the camera path or keys move them
  passes::FrameParams params;            // this frame's camera, lights, exposure, indirect on/off
};

// The renderer's pass times of the frame that began (CPU) at cpuStartMs, into the profiler.
void recordProfile(FrameLoop& loop, uint64_t frame, double cpuStartMs);

// --frames frames offscreen (default 8); writes the last one as walkthrough.png and .exr|pfm.
void renderHeadless(FrameLoop& loop);

// Frames into the window's swapchain until it closes (or --frames).
void renderWindow(FrameLoop& loop, const vk::Context& ctx, vk::Window& window);

}  // namespace bounce::walkthrough
