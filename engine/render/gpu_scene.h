#pragma once
// The scene's geometry, materials and textures on the GPU, uploaded once and shared by the
// passes that draw it (shadow maps, forward shading). Vertices are world space.
#include <vulkan/vulkan.h>

#include <vector>

#include "engine/scene/scene.h"
#include "engine/vk/resources.h"

namespace bounce::render {

struct GpuMaterial {
  glm::vec4 baseColor{1};
  glm::vec3 emissive{0};
  float alphaCutoff = 0.5f;
  uint32_t flags = 0;            // BOUNCE_MATERIAL_* (shaders/shared.h)
  VkImageView texture = VK_NULL_HANDLE;  // the white texture when untextured
};

struct Draw {
  uint32_t firstIndex = 0, indexCount = 0;
  uint32_t material = 0;
  bool castsShadow = true;  // false for emissive primitives (an area light's quad)
};

class GpuScene {
 public:
  GpuScene(const vk::Context& ctx, const scene::Scene& scene);
  ~GpuScene();
  GpuScene(const GpuScene&) = delete;
  GpuScene& operator=(const GpuScene&) = delete;

  const scene::Scene& scene() const { return scene_; }
  VkBuffer vertexBuffer() const { return vertices_.buffer; }
  VkBuffer indexBuffer() const { return indices_.buffer; }
  uint32_t vertexCount() const { return uint32_t(scene_.vertices.size()); }
  const std::vector<Draw>& draws() const { return draws_; }
  const std::vector<GpuMaterial>& materials() const { return materials_; }
  VkSampler sampler() const { return sampler_; }
  VkDeviceSize bytes() const;  // GPU memory held (geometry + textures)
  // Binds the vertex buffer (binding 0) and the uint32 index buffer.
  void bindGeometry(VkCommandBuffer cmd) const;

  // Vertex input layout of scene::Vertex (position 0, normal 1, uv 2).
  static std::vector<VkVertexInputBindingDescription> vertexBindings();
  static std::vector<VkVertexInputAttributeDescription> vertexAttributes();

 private:
  const vk::Context& ctx_;
  const scene::Scene& scene_;
  vk::Buffer vertices_, indices_;
  std::vector<vk::Image> textures_;
  vk::Image white_;
  VkSampler sampler_ = VK_NULL_HANDLE;
  std::vector<GpuMaterial> materials_;
  std::vector<Draw> draws_;
};

}  // namespace bounce::render
