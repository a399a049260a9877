#include "engine/render/gpu_scene.h"

#include <cstddef>

#include "engine/error.h"
#include "engine/vk/context.h"
#include "shaders/shared.h"

namespace bounce::render {

GpuScene::GpuScene(const vk::Context& ctx, const scene::Scene& scene) : ctx_(ctx), scene_(scene) {
  if (scene.vertices.empty() || scene.indices.empty())
    throw Error(scene.source.string() + ": the scene has no triangles to draw");
  const VkDeviceSize vbytes = scene.vertices.size() * sizeof(scene::Vertex);
  const VkDeviceSize ibytes = scene.indices.size() * sizeof(uint32_t);
  vertices_ = vk::Buffer(ctx, vbytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                         vk::MemoryUse::DeviceLocal, "scene vertices");
  vertices_.upload(scene.vertices.data(), vbytes);
  indices_ = vk::Buffer(ctx, ibytes, VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                        vk::MemoryUse::DeviceLocal, "scene indices");
  indices_.upload(scene.indices.data(), ibytes);

  const uint8_t white[4] = {255, 255, 255, 255};
  white_ = vk::createTexture2D(ctx, white, 1, 1, VK_FORMAT_R8G8B8A8_SRGB, "white");
  for (const scene::Texture& t : scene.textures) {
    if (t.width == 0 || t.rgba8.empty()) {
      textures_.emplace_back();  // undecodable: materials fall back to their factor
      continue;
    }
    textures_.push_back(vk::createTexture2D(ctx, t.rgba8.data(), t.width, t.height, VK_FORMAT_R8G8B8A8_SRGB,
                                            t.name.c_str()));
  }
  sampler_ = vk::createSampler(ctx, VK_FILTER_LINEAR, VK_SAMPLER_ADDRESS_MODE_REPEAT);

  for (const scene::Material& m : scene.materials) {
    GpuMaterial g;
    g.baseColor = m.baseColorFactor;
    g.emissive = m.emissive;
    g.alphaCutoff = m.alphaCutoff;
    g.texture = white_.view;
    if (m.baseColorTexture >= 0 && size_t(m.baseColorTexture) < textures_.size() &&
        textures_[m.baseColorTexture]) {
      g.texture = textures_[m.baseColorTexture].view;
      g.flags |= BOUNCE_MATERIAL_TEXTURED;
    }
    if (m.alphaMode == scene::AlphaMode::Mask) g.flags |= BOUNCE_MATERIAL_MASK;
    if (m.doubleSided) g.flags |= BOUNCE_MATERIAL_DOUBLE_SIDED;
    materials_.push_back(g);
  }
  for (const scene::Primitive& p : scene.primitives) {
    if (p.indexCount == 0) continue;
    // Emitters do not cast shadows: an area light's own quad sits at its shadow map's centre.
    const glm::vec3 e = scene.materials[p.material].emissive;
    const bool emissive = e.x > 0 || e.y > 0 || e.z > 0;
    draws_.push_back({p.firstIndex, p.indexCount, p.material, !emissive});
  }
}

GpuScene::~GpuScene() {
  if (sampler_) vkDestroySampler(ctx_.device(), sampler_, nullptr);
}

VkDeviceSize GpuScene::bytes() const {
  VkDeviceSize total = vertices_.size + indices_.size;
  for (const vk::Image& t : textures_)
    if (t) total += VkDeviceSize(t.extent.width) * t.extent.height * 4 * 4 / 3;  // with mips
  return total;
}

void GpuScene::bindGeometry(VkCommandBuffer cmd) const {
  const VkDeviceSize offset = 0;
  vkCmdBindVertexBuffers(cmd, 0, 1, &vertices_.buffer, &offset);
  vkCmdBindIndexBuffer(cmd, indices_.buffer, 0, VK_INDEX_TYPE_UINT32);
}

std::vector<VkVertexInputBindingDescription> GpuScene::vertexBindings() {
  return {{0, sizeof(scene::Vertex), VK_VERTEX_INPUT_RATE_VERTEX}};
}

std::vector<VkVertexInputAttributeDescription> GpuScene::vertexAttributes() {
  return {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(scene::Vertex, position))},
          {1, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(scene::Vertex, normal))},
          {2, 0, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(scene::Vertex, uv))}};
}

}  // namespace bounce::render
