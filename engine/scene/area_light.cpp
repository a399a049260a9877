#include "engine/scene/area_light.h"

#include <algorithm>
#include <cmath>

namespace bounce::scene {

std::optional<Light> areaLightFromQuad(const Vertex* vertices, const uint32_t* indices,
                                       size_t indexCount, glm::vec3 radiance, std::string* why) {
  if (indexCount != 6) {
    *why = "has " + std::to_string(indexCount / 3) + " triangles, an area light needs 2 (a quad)";
    return std::nullopt;
  }
  glm::vec3 a[3], b[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = vertices[indices[k]].position;
    b[k] = vertices[indices[3 + k]].position;
  }
  float scale = 0;
  for (int k = 0; k < 3; ++k)
    scale = std::max({scale, glm::length(a[k] - a[(k + 1) % 3]), glm::length(b[k] - b[(k + 1) % 3])});
  const float eps = 1e-4f * scale;
  auto same = [eps](glm::vec3 p, glm::vec3 q) { return glm::length(p - q) <= eps; };

  // The diagonal is the edge both triangles share; the other two corners are opposite.
  int sharedA[2], sharedB[2], shared = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (same(a[i], b[j])) {
        if (shared < 2) sharedA[shared] = i, sharedB[shared] = j;
        ++shared;
      }
  if (shared != 2) {
    *why = "its two triangles do not share exactly one edge";
    return std::nullopt;
  }
  glm::vec3 p = a[sharedA[0]], q = a[sharedA[1]];
  glm::vec3 r = a[3 - sharedA[0] - sharedA[1]], s = b[3 - sharedB[0] - sharedB[1]];
  if (!same(p + q, r + s)) {  // diagonals bisect each other <=> parallelogram (hence planar)
    *why = "its corners do not form a planar parallelogram";
    return std::nullopt;
  }
  glm::vec3 normalA = glm::cross(a[1] - a[0], a[2] - a[0]);
  glm::vec3 normalB = glm::cross(b[1] - b[0], b[2] - b[0]);
  if (!(glm::dot(normalA, normalB) > 0) || !(glm::length(normalA) > 0)) {
    *why = "its two triangles face opposite ways";
    return std::nullopt;
  }
  float peak = std::max({radiance.r, radiance.g, radiance.b});
  if (!(peak > 0)) {
    *why = "its material is not emissive";
    return std::nullopt;
  }

  Light light;
  light.type = LightType::Area;
  light.position = 0.5f * (p + q);
  light.extentU = 0.5f * (p - r);  // r = centre - extentU - extentV
  light.extentV = 0.5f * (q - r);
  light.direction = glm::normalize(normalA);
  if (glm::dot(glm::cross(light.extentU, light.extentV), light.direction) < 0)
    std::swap(light.extentU, light.extentV);
  light.color = radiance / peak;
  light.intensity = peak;
  return light;
}

}  // namespace bounce::scene
