#include "passes/shadow_maps.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <glm/gtc/matrix_transform.hpp>

#include "engine/error.h"
#include "engine/vk/check.h"
#include "engine/vk/context.h"
#include "shadow_frag.spv.h"
#include "shadow_vert.spv.h"

namespace bounce::passes {
namespace {

constexpr VkFormat kDepth = VK_FORMAT_D32_SFLOAT;

// Cube face frames in Vulkan's face order, with the conventional up vectors.
const glm::vec3 kFaceForward[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
const glm::vec3 kFaceUp[6] = {{0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, -1, 0}, {0, -1, 0}};

glm::vec3 anyPerpendicular(glm::vec3 d) {
  return std::abs(d.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
}

}  // namespace

glm::vec2 areaShadowSample(uint32_t k, uint32_t n) {
  if (n <= 1) return glm::vec2(0);
  uint32_t bits = 0;
  while ((1u << bits) < n) ++bits;
  uint32_t r = k;  // the bits of k reversed within `bits` bits: the radical inverse in base 2
  r = ((r >> 1) & 0x55555555u) | ((r & 0x55555555u) << 1);
  r = ((r >> 2) & 0x33333333u) | ((r & 0x33333333u) << 2);
  r = ((r >> 4) & 0x0F0F0F0Fu) | ((r & 0x0F0F0F0Fu) << 4);
  r = ((r >> 8) & 0x00FF00FFu) | ((r & 0x00FF00FFu) << 8);
  r = (r >> 16) | (r << 16);
  r >>= 32 - bits;
  return glm::vec2((float(k) + 0.5f) / float(n), (float(r) + 0.5f) / float(n)) * 2.0f - 1.0f;
}

LightSetup setupLights(const std::vector<scene::Light>& lights, const scene::Bounds& bounds,
                       const ShadowSettings& settings) {
  if (lights.size() > BOUNCE_MAX_LIGHTS)
    throw Error("the scene has " + std::to_string(lights.size()) + " lights; bounce shades at most " +
                std::to_string(BOUNCE_MAX_LIGHTS));
  const uint32_t areaSamples = settings.areaSamples;
  if (areaSamples < 1 || areaSamples > kMaxAreaSamples || (areaSamples & (areaSamples - 1)))
    throw Error("shadow settings: areaSamples " + std::to_string(areaSamples) +
                " is not a power of two in 1.." + std::to_string(kMaxAreaSamples));
  LightSetup out;
  out.cubeSize = settings.cubeSize;
  if (areaSamples > 1)
    for (const scene::Light& l : lights)
      if (l.type == scene::LightType::Area) out.cubeSize = std::min(settings.cubeSize, settings.areaCubeSize);
  const float diag = std::max(bounds.diagonal(), 1e-6f);
  uint32_t cubeLights = 0;
  for (const scene::Light& l : lights) {
    gpu::GpuLight g{};
    int type = BOUNCE_LIGHT_POINT;
    switch (l.type) {
      case scene::LightType::Point: type = BOUNCE_LIGHT_POINT; break;
      case scene::LightType::Spot: type = BOUNCE_LIGHT_SPOT; break;
      case scene::LightType::Directional: type = BOUNCE_LIGHT_DIRECTIONAL; break;
      case scene::LightType::Area: type = BOUNCE_LIGHT_AREA; break;
    }
    const glm::vec3 dir = glm::normalize(l.direction);
    g.position = glm::vec4(l.position, float(type));
    g.direction = glm::vec4(dir, l.range);
    g.radiance = glm::vec4(l.color * l.intensity, l.type == scene::LightType::Area ? l.area() : 0.0f);
    g.cone = glm::vec4(std::cos(l.outerConeAngle), std::cos(l.innerConeAngle), 0, BOUNCE_SHADOW_NONE);
    g.extentU = glm::vec4(l.extentU, 0);
    g.extentV = glm::vec4(l.extentV, 0);
    // Near plane: a thousandth of the scene (or of the light's range); far: past the scene.
    const float farPlane = l.range > 0 ? l.range : 2.0f * (diag + glm::length(l.position - bounds.centre()));
    const float nearPlane = std::max(1e-3f * diag, 1e-6f);
    const bool cube = l.type == scene::LightType::Point || l.type == scene::LightType::Area;
    const uint32_t cubes = l.type == scene::LightType::Area ? areaSamples : 1;
    if (cube && cubeLights < BOUNCE_MAX_SHADOW_CUBES && out.cubeCount + cubes <= kMaxShadowCubeMaps) {
      const glm::mat4 proj = glm::perspectiveRH_ZO(glm::radians(90.0f), 1.0f, nearPlane, farPlane);
      for (uint32_t k = 0; k < cubes; ++k) {
        const glm::vec2 st = areaShadowSample(k, cubes);
        const glm::vec3 c = l.position + st.x * l.extentU + st.y * l.extentV;
        for (int f = 0; f < 6; ++f) {
          out.cubeFaceViewProj.push_back(proj * glm::lookAtRH(c, c + kFaceForward[f], kFaceUp[f]));
          // The face's frustum corners are forward +- side +- up; all on or behind the
          // emitter's plane: nothing there is lit by it.
          bool drawn = l.type != scene::LightType::Area;
          const glm::vec3 side = glm::cross(kFaceForward[f], kFaceUp[f]);
          for (int corner = 0; corner < 4 && !drawn; ++corner) {
            const glm::vec3 d =
                kFaceForward[f] + ((corner & 1) ? side : -side) + ((corner & 2) ? kFaceUp[f] : -kFaceUp[f]);
            drawn = glm::dot(d, dir) > 1e-4f;
          }
          out.cubeFaceDrawn.push_back(drawn);
        }
      }
      g.cone.z = float(out.cubeCount);
      g.cone.w = BOUNCE_SHADOW_CUBE;
      g.extentU.w = float(cubes);
      out.cubeCount += cubes;
      ++cubeLights;
      const float texel = 2.0f / float(out.cubeSize);  // face spans [-1,1] at unit distance
      g.shadowParams = glm::vec4(nearPlane, farPlane, 1.5e-3f * diag, texel);
    } else if (!cube && out.mapCount < BOUNCE_MAX_SHADOW_2D) {
      glm::mat4 viewProj;
      float worldTexel;
      if (l.type == scene::LightType::Directional) {
        // Orthographic over the bounds' corners as the light sees them: tighter than the
        // bounding sphere (a long, flat scene like Sponza gets about twice the texels).
        const glm::vec3 c = bounds.centre();
        const float r = 0.5f * diag;
        const glm::mat4 view = glm::lookAtRH(c - dir * r * 2.0f, c, anyPerpendicular(dir));
        glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
        for (int k = 0; k < 8; ++k) {
          const glm::vec3 corner((k & 1) ? bounds.max.x : bounds.min.x, (k & 2) ? bounds.max.y : bounds.min.y,
                                 (k & 4) ? bounds.max.z : bounds.min.z);
          const glm::vec3 v = bounds.empty() ? c : glm::vec3(view * glm::vec4(corner, 1.0f));
          lo = glm::min(lo, v);
          hi = glm::max(hi, v);
        }
        // A margin of a few texels keeps casters on the border inside; depth: the view looks
        // down -z, so distances are -z.
        const glm::vec2 margin =
            4.0f * glm::max(glm::vec2(hi - lo), glm::vec2(1e-6f * diag)) / float(settings.mapSize);
        lo -= glm::vec3(margin, 0.01f * r);
        hi += glm::vec3(margin, 0.01f * r);
        viewProj = glm::orthoRH_ZO(lo.x, hi.x, lo.y, hi.y, std::max(0.0f, -hi.z), -lo.z) * view;
        worldTexel = std::max(hi.x - lo.x, hi.y - lo.y) / float(settings.mapSize);
      } else {
        const float fov = std::clamp(2.0f * l.outerConeAngle + 0.1f, 0.1f, 3.0f);
        viewProj = glm::perspectiveRH_ZO(fov, 1.0f, nearPlane, farPlane) *
                   glm::lookAtRH(l.position, l.position + dir, anyPerpendicular(dir));
        worldTexel = 2.0f * std::tan(0.5f * fov) * 0.5f * diag / float(settings.mapSize);
      }
      out.mapViewProj.push_back(viewProj);
      g.shadowMatrix = viewProj;
      g.cone.z = float(out.mapCount++);
      g.cone.w = BOUNCE_SHADOW_2D;
      // Normal offset: a quarter texel. Acne is kept off by the casters' slope-scaled depth
      // bias; a larger offset lets light leak through thin casters and the curved undersides
      // of Sponza's arches (1.5 texels: direct-image SSIM against the path tracer 0.961, 0.25:
      // 0.974 at 4096).
      g.shadowParams = glm::vec4(0, 0, 0.25f * worldTexel, 1.0f / float(settings.mapSize));
    }
    out.lights.push_back(g);
  }
  return out;
}

ShadowMaps::ShadowMaps(const vk::Context& ctx, const render::GpuScene& scene, const ShadowSettings& settings)
    : ctx_(ctx), scene_(scene), settings_(settings) {
  if (settings.cubeSize < 16 || settings.cubeSize > 8192 || settings.mapSize < 16 ||
      settings.mapSize > 16384 || settings.areaCubeSize < 16 || settings.areaCubeSize > 8192)
    throw Error("shadow map sizes must be within 16..8192 (cube) and 16..16384 (2D)");
  if (settings.areaSamples < 1 || settings.areaSamples > kMaxAreaSamples ||
      (settings.areaSamples & (settings.areaSamples - 1)))
    throw Error("shadow settings: areaSamples " + std::to_string(settings.areaSamples) +
                " is not a power of two in 1.." + std::to_string(kMaxAreaSamples));
  vk::GraphicsPipelineDesc d;
  d.vertexSpirv = spv_shadow_vert;
  d.pushConstantBytes = sizeof(gpu::ShadowPush);
  d.vertexBindings = render::GpuScene::vertexBindings();
  for (const auto& a : render::GpuScene::vertexAttributes())
    if (a.location != 1) d.vertexAttributes.push_back(a);  // no normals in depth-only drawing
  d.depthFormat = kDepth;
  d.cullMode = VK_CULL_MODE_NONE;  // thin and single-sided geometry must still cast
  d.depthCompare = VK_COMPARE_OP_LESS_OR_EQUAL;
  d.depthBias = true;
  d.name = "shadow opaque";
  opaque_ = vk::createGraphicsPipeline(ctx, d);
  d.fragmentSpirv = spv_shadow_frag;
  d.bindings = {{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_SHADER_STAGE_FRAGMENT_BIT}};
  d.name = "shadow masked";
  masked_ = vk::createGraphicsPipeline(ctx, d);
}

ShadowMaps::~ShadowMaps() {
  for (VkImageView v : cubeLayerViews_) vkDestroyImageView(ctx_.device(), v, nullptr);
  for (VkImageView v : mapLayerViews_) vkDestroyImageView(ctx_.device(), v, nullptr);
}

void ShadowMaps::ensureImages(const LightSetup& lights) {
  // Without lights of a kind, a 1x1 placeholder keeps the forward pass's bindings valid.
  const uint32_t cubeLayers = 6 * std::max(lights.cubeCount, 1u);
  const uint32_t mapLayers = std::max(lights.mapCount, 1u);
  const uint32_t cubeSize = lights.cubeCount ? lights.cubeSize : 1;
  const uint32_t mapSize = lights.mapCount ? settings_.mapSize : 1;
  auto layerViews = [&](const vk::Image& img, uint32_t layers, std::vector<VkImageView>& views) {
    for (VkImageView v : views) vkDestroyImageView(ctx_.device(), v, nullptr);
    views.clear();
    for (uint32_t i = 0; i < layers; ++i) {
      VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
      vi.image = img.image;
      vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
      vi.format = kDepth;
      vi.subresourceRange = {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, i, 1};
      VkImageView v;
      BOUNCE_VK(vkCreateImageView(ctx_.device(), &vi, nullptr, &v));
      views.push_back(v);
    }
  };
  // The shaders sample samplerCubeArrayShadow and sampler2DArrayShadow: array views always.
  auto replaceWholeView = [&](vk::Image& img, VkImageViewType type, uint32_t layers) {
    vkDestroyImageView(ctx_.device(), img.view, nullptr);
    VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vi.image = img.image;
    vi.viewType = type;
    vi.format = kDepth;
    vi.subresourceRange = {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, 0, layers};
    BOUNCE_VK(vkCreateImageView(ctx_.device(), &vi, nullptr, &img.view));
  };
  const VkImageUsageFlags usage = VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT;
  if (cubeLayers != cubeLayers_ || cubeSize != cubeSize_) {
    cubes_ = vk::Image(ctx_, kDepth, {cubeSize, cubeSize}, usage, 1, cubeLayers, true,
                       "shadow cubes");
    replaceWholeView(cubes_, VK_IMAGE_VIEW_TYPE_CUBE_ARRAY, cubeLayers);
    layerViews(cubes_, cubeLayers, cubeLayerViews_);
    cubeLayers_ = cubeLayers;
    cubeSize_ = cubeSize;
    everRendered_ = false;
  }
  if (mapLayers != mapLayers_ || mapSize != mapSize_) {
    maps_ = vk::Image(ctx_, kDepth, {mapSize, mapSize}, usage, 1, mapLayers, false, "shadow maps");
    replaceWholeView(maps_, VK_IMAGE_VIEW_TYPE_2D_ARRAY, mapLayers);
    layerViews(maps_, mapLayers, mapLayerViews_);
    mapLayers_ = mapLayers;
    mapSize_ = mapSize;
    everRendered_ = false;
  }
}

ShadowMapsOutput ShadowMaps::addToGraph(fg::Graph& graph, const LightSetup& lights, bool render) {
  ensureImages(lights);
  render = render || !everRendered_;
  const fg::Access before = everRendered_ ? fg::Access::SampledFragment : fg::Access::None;
  ShadowMapsOutput out;
  out.cubes = graph.importImage("shadow cubes", cubes_.image, cubes_.view,
                                {kDepth, {cubeSize_, cubeSize_}, cubeLayers_, 1, true}, before,
                                fg::Access::SampledFragment);
  out.maps = graph.importImage("shadow maps", maps_.image, maps_.view,
                               {kDepth, {mapSize_, mapSize_}, mapLayers_, 1, false}, before,
                               fg::Access::SampledFragment);
  if (!render) return out;
  everRendered_ = true;

  struct Data {
    fg::ImageHandle cubes, maps;
  };
  const auto& data = graph.addPass<Data>(
      "shadow maps",
      [&](fg::PassBuilder& b, Data& d) {
        d.cubes = b.write(out.cubes, fg::Access::DepthAttachment);
        d.maps = b.write(out.maps, fg::Access::DepthAttachment);
      },
      [this, lights](const Data& d, fg::PassContext& pc) {
        VkCommandBuffer cmd = pc.cmd;
        // viewProj null: the layer belongs to no light and is only cleared.
        auto renderLayer = [&](VkImageView view, uint32_t size, const glm::mat4* viewProj) {
          VkRenderingAttachmentInfo depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
          depth.imageView = view;
          depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
          depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
          depth.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
          depth.clearValue.depthStencil = {1.0f, 0};
          VkRenderingInfo ri{VK_STRUCTURE_TYPE_RENDERING_INFO};
          ri.renderArea = {{0, 0}, {size, size}};
          ri.layerCount = 1;
          ri.pDepthAttachment = &depth;
          ctx_.fn().cmdBeginRendering(cmd, &ri);
          if (!viewProj) {
            ctx_.fn().cmdEndRendering(cmd);
            return;
          }
          vk::setViewportAndScissor(cmd, {size, size});
          scene_.bindGeometry(cmd);
          gpu::ShadowPush push{};
          push.viewProj = *viewProj;
          const vk::Pipeline* bound = nullptr;
          for (const render::Draw& draw : scene_.draws()) {
            if (!draw.castsShadow) continue;
            const render::GpuMaterial& m = scene_.materials()[draw.material];
            const bool masked = m.flags & BOUNCE_MATERIAL_MASK;
            const vk::Pipeline& p = masked ? masked_ : opaque_;
            if (bound != &p) {
              vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p.pipeline);
              vkCmdSetDepthBias(cmd, 1.25f, 0.0f, 1.75f);
              bound = &p;
            }
            if (masked) {
              vk::DescriptorWrites()
                  .image(0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, m.texture,
                         VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, scene_.sampler())
                  .push(ctx_, cmd, p);
              push.baseColorCutoff = glm::vec4(m.baseColor);
              std::memcpy(&push.flags.y, &m.alphaCutoff, 4);
            }
            push.flags.x = m.flags;
            vkCmdPushConstants(cmd, p.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                               sizeof(push), &push);
            vkCmdDrawIndexed(cmd, draw.indexCount, 1, draw.firstIndex, 0, 0);
          }
          ctx_.fn().cmdEndRendering(cmd);
        };
        // Every layer is cleared (lights without a map still need defined contents).
        for (uint32_t layer = 0; layer < cubeLayerViews_.size(); ++layer)
          renderLayer(cubeLayerViews_[layer], cubeSize_,
                      layer < lights.cubeFaceViewProj.size() && lights.cubeFaceDrawn[layer]
                          ? &lights.cubeFaceViewProj[layer]
                          : nullptr);
        for (uint32_t layer = 0; layer < mapLayerViews_.size(); ++layer)
          renderLayer(mapLayerViews_[layer], mapSize_,
                      layer < lights.mapViewProj.size() ? &lights.mapViewProj[layer] : nullptr);
      });
  out.cubes = data.cubes;
  out.maps = data.maps;
  return out;
}

VkDeviceSize ShadowMaps::bytes() const {
  return VkDeviceSize(cubeLayers_) * cubeSize_ * cubeSize_ * 4 + VkDeviceSize(mapLayers_) * mapSize_ * mapSize_ * 4;
}

}  // namespace bounce::passes
