#include "passes/renderer.h"

#include <cstdio>
#include <cstring>
#include <glm/gtc/packing.hpp>

#include "engine/camera/scene_view.h"
#include "engine/vk/check.h"
#include "engine/vk/context.h"
#include "engine/vk/window.h"
#include "passes/readback.h"

namespace bounce::passes {
namespace {

constexpr VkFormat kOffscreenFormat = VK_FORMAT_R8G8B8A8_UNORM;

}  // namespace

Renderer::Renderer(const vk::Context& ctx, const scene::Scene& scene, const RendererSettings& settings,
                   const bake::Bake* bake)
    : Renderer(ctx, scene, settings, std::unique_ptr<GiChain>()) {
  if (bake) gi_ = std::make_unique<RadiosityPasses>(ctx, *bake, gpuScene_.vertexCount(), settings.gi);
}

Renderer::Renderer(const vk::Context& ctx, const scene::Scene& scene, const RendererSettings& settings,
                   std::unique_ptr<GiChain> gi)
    : ctx_(ctx),
      gpuScene_(ctx, scene),
      shadowSettings_(settings.shadows),
      shadows_(ctx, gpuScene_, settings.shadows),
      forward_(ctx, gpuScene_),
      display_(ctx, settings.view),
      pool_(ctx.device(), ctx.physicalDevice()),
      timer_(ctx.device(), ctx.physicalDevice(), ctx.queueFamily()),
      gi_(std::move(gi)) {
  labels_.begin = ctx.fn().cmdBeginDebugUtilsLabel;
  labels_.end = ctx.fn().cmdEndDebugUtilsLabel;
  const VkDeviceSize indirectBytes = VkDeviceSize(gpuScene_.vertexCount()) * 16;
  indirect_ = vk::Buffer(ctx, indirectBytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::DeviceLocal,
                         "indirect irradiance");
  std::vector<float> zeros(size_t(gpuScene_.vertexCount()) * 4, 0.0f);
  indirect_.upload(zeros.data(), indirectBytes);

  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = ctx.commandPool();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  BOUNCE_VK(vkAllocateCommandBuffers(ctx.device(), &ai, &cmd_));
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  fci.flags = VK_FENCE_CREATE_SIGNALED_BIT;
  BOUNCE_VK(vkCreateFence(ctx.device(), &fci, nullptr, &fence_));
  VkSemaphoreCreateInfo sci{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  BOUNCE_VK(vkCreateSemaphore(ctx.device(), &sci, nullptr, &acquired_));
}

Renderer::~Renderer() {
  vkDeviceWaitIdle(ctx_.device());
  vkDestroySemaphore(ctx_.device(), acquired_, nullptr);
  vkDestroyFence(ctx_.device(), fence_, nullptr);
  vkFreeCommandBuffers(ctx_.device(), ctx_.commandPool(), 1, &cmd_);
}

Renderer::Built Renderer::buildFrame(fg::Graph& graph, const FrameParams& params, VkExtent2D extent,
                                     fg::ImageHandle target, VkFormat targetFormat) {
  const scene::Scene& scene = gpuScene_.scene();
  const LightSetup lights = setupLights(params.lights, scene.bounds, shadowSettings_);
  const bool lightsChanged = !lastLights_ || *lastLights_ != params.lights;
  lastLights_ = params.lights;

  gpu::FrameUniforms frame{};
  const float aspect = float(extent.width) / float(extent.height);
  frame.viewProj = params.camera.projection(aspect, camera::nearPlane(scene), 0.0f) * params.camera.view();
  frame.cameraPosition = glm::vec4(params.camera.position, 1.0f);
  frame.counts = glm::uvec4(uint32_t(lights.lights.size()), params.indirect ? BOUNCE_FRAME_INDIRECT : 0u, 0, 0);
  for (size_t i = 0; i < lights.lights.size(); ++i) frame.lights[i] = lights.lights[i];

  ForwardInputs in;
  in.shadows = shadows_.addToGraph(graph, lights, lightsChanged);
  in.indirect = graph.importBuffer("indirect irradiance", indirect_.buffer, {indirect_.size},
                                   indirectImported_ ? fg::Access::StorageReadVertex : fg::Access::None,
                                   fg::Access::StorageReadVertex);
  indirectImported_ = true;
  // GI runs when its inputs changed: the lights (or indirect light was just switched back on),
  // and for the temporal method on the frames after that until its estimate has settled.
  const bool giInputsChanged = !giLights_ || *giLights_ != params.lights;
  const bool newWork = gi_ && gi_->prepare(params.camera);  // every frame: a new operator to stream
  const bool runGi = gi_ && params.indirect &&
                     (params.forceGi || giInputsChanged || newWork || giFramesSinceChange_ < gi_->settleFrames());
  if (runGi) {
    in.indirect = gi_->addToGraph(graph, frame, in.shadows, in.indirect);
    if (giInputsChanged) giFramesSinceChange_ = 0;
    ++giFramesSinceChange_;
    giLights_ = params.lights;
  }
  in.extent = extent;
  const ForwardOutput fwd = forward_.addToGraph(graph, in, frame);
  const fg::ImageHandle shown =
      display_.addToGraph(graph, fwd.hdr, target, targetFormat, extent, params.exposureEV);
  return {fwd.hdr, shown};
}

void Renderer::submit(fg::Graph& graph, VkSemaphore wait, VkSemaphore signal) {
  plan_ = graph.compile();
  graphviz_ = graph.graphviz(plan_);
  BOUNCE_VK(vkResetCommandBuffer(cmd_, 0));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  BOUNCE_VK(vkBeginCommandBuffer(cmd_, &bi));
  graph.execute(plan_, cmd_, pool_, timer_.supported() ? &timer_ : nullptr, &labels_, ctx_.fn().cmdPipelineBarrier2);
  BOUNCE_VK(vkEndCommandBuffer(cmd_));
  BOUNCE_VK(vkResetFences(ctx_.device(), 1, &fence_));
  const VkPipelineStageFlags waitStage = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.waitSemaphoreCount = wait ? 1 : 0;
  si.pWaitSemaphores = &wait;
  si.pWaitDstStageMask = &waitStage;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  si.signalSemaphoreCount = signal ? 1 : 0;
  si.pSignalSemaphores = &signal;
  BOUNCE_VK(vkQueueSubmit(ctx_.queue(), 1, &si, fence_));
  BOUNCE_VK(vkWaitForFences(ctx_.device(), 1, &fence_, VK_TRUE, UINT64_MAX));
  timings_ = timer_.supported() ? timer_.results() : std::vector<fg::PassTiming>{};
}

FrameImages Renderer::renderOffscreen(const FrameParams& params, VkExtent2D extent, bool readHdr) {
  if (extent.width == 0 || extent.height == 0 || extent.width > 16384 || extent.height > 16384)
    throw Error("image size " + std::to_string(extent.width) + "x" + std::to_string(extent.height) +
                " is outside 1..16384");
  const VkDeviceSize ldrBytes = VkDeviceSize(extent.width) * extent.height * 4;
  const VkDeviceSize hdrBytes = VkDeviceSize(extent.width) * extent.height * 8;
  if (!readbackLdr_ || readbackLdr_->size != ldrBytes)
    readbackLdr_ = std::make_unique<vk::Buffer>(ctx_, ldrBytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                                vk::MemoryUse::HostVisible, "readback display");
  if (readHdr && (!readbackHdr_ || readbackHdr_->size != hdrBytes))
    readbackHdr_ = std::make_unique<vk::Buffer>(ctx_, hdrBytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                                vk::MemoryUse::HostVisible, "readback hdr");
  fg::Graph graph;
  const Built built = buildFrame(graph, params, extent, fg::ImageHandle{}, kOffscreenFormat);
  addReadback(graph, "display", built.target, readbackLdr_->buffer, ldrBytes);
  if (readHdr) addReadback(graph, "hdr", built.hdr, readbackHdr_->buffer, hdrBytes);
  submit(graph, VK_NULL_HANDLE, VK_NULL_HANDLE);

  FrameImages out;
  out.display = image::ImageRGBA8(extent.width, extent.height);
  std::memcpy(out.display.pixels.data(), readbackLdr_->mapped, ldrBytes);
  if (readHdr) {
    out.hdr = image::ImageRGBA32F(extent.width, extent.height);
    const uint64_t* half4 = static_cast<const uint64_t*>(readbackHdr_->mapped);
    for (size_t i = 0; i < size_t(extent.width) * extent.height; ++i) {
      const glm::vec4 v = glm::unpackHalf4x16(half4[i]);
      std::memcpy(&out.hdr.pixels[i * 4], &v, sizeof(v));
    }
  }
  return out;
}

bool Renderer::renderToSwapchain(const FrameParams& params, vk::Swapchain& swapchain) {
  uint32_t index = 0;
  if (!swapchain.acquire(acquired_, &index)) return false;
  fg::Graph graph;
  const fg::ImageDesc desc{swapchain.format(), swapchain.extent()};
  const fg::ImageHandle image = graph.importImage("swapchain", swapchain.image(index), swapchain.view(index), desc,
                                                  fg::Access::None, fg::Access::Present);
  buildFrame(graph, params, swapchain.extent(), image, swapchain.format());
  submit(graph, acquired_, swapchain.renderFinished(index));
  return swapchain.present(swapchain.renderFinished(index), index);
}

}  // namespace bounce::passes
