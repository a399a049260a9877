#pragma once
// Scenes built in code for tests: quads (two triangles, one primitive each) and materials,
// with the bounds kept up to date.
#include <string>

#include <glm/glm.hpp>

#include "engine/scene/scene.h"

namespace bounce::test {

struct QuadScene {
  scene::Scene s;

  uint32_t material(glm::vec3 albedo, glm::vec3 emissive = glm::vec3(0), bool doubleSided = false,
                    int texture = -1) {
    scene::Material m;
    m.baseColorFactor = glm::vec4(albedo, 1.0f);
    m.baseColorTexture = texture;
    m.emissive = emissive;
    m.doubleSided = doubleSided;
    m.meanAlbedo = albedo;
    s.materials.push_back(m);
    return uint32_t(s.materials.size() - 1);
  }
  // Corners c -+ u -+ v, counter-clockwise seen from cross(u, v) (the front); uv (0,0) at
  // c - u - v to (1,1) at c + u + v. Returns the primitive's index.
  uint32_t quad(glm::vec3 c, glm::vec3 u, glm::vec3 v, uint32_t mat, bool areaLight = false) {
    const glm::vec3 n = glm::normalize(glm::cross(u, v));
    const uint32_t base = uint32_t(s.vertices.size());
    const glm::vec3 p[4] = {c - u - v, c + u - v, c + u + v, c - u + v};
    const glm::vec2 uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int i = 0; i < 4; ++i) {
      s.vertices.push_back({p[i], n, uv[i]});
      s.bounds.extend(p[i]);
    }
    scene::Primitive prim;
    prim.firstIndex = uint32_t(s.indices.size());
    prim.indexCount = 6;
    prim.material = mat;
    prim.areaLight = areaLight;
    prim.name = "quad" + std::to_string(s.primitives.size());
    for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) s.indices.push_back(base + i);
    s.primitives.push_back(prim);
    return uint32_t(s.primitives.size() - 1);
  }
};

}  // namespace bounce::test
