#pragma once
// The furnace: a closed cube whose every patch receives exactly what it sends, so with albedo
// rho and emitted radiosity e every patch's radiosity is e / (1 - rho) for infinite bounces.
#include <string>

#include <glm/glm.hpp>

#include "engine/scene/scene.h"

namespace bounce::test {

// A closed cube of side `size` seen from inside: 6 quads, normals inward, one material of
// albedo rho emitting radiance e/pi (radiosity e).
inline scene::Scene furnaceBox(float size, float rho, float e) {
  scene::Scene s;
  scene::Material m;
  m.name = "furnace";
  m.baseColorFactor = glm::vec4(rho, rho, rho, 1);
  m.meanAlbedo = glm::vec3(rho);
  m.emissive = glm::vec3(e / 3.14159265358979323846f);
  s.materials.push_back(m);
  const glm::vec3 c[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  // Faces as corner indices, counter-clockwise seen from inside.
  const int faces[6][4] = {{0, 1, 2, 3}, {5, 4, 7, 6}, {4, 0, 3, 7}, {1, 5, 6, 2}, {4, 5, 1, 0}, {3, 2, 6, 7}};
  for (int f = 0; f < 6; ++f) {
    const glm::vec3 a = c[faces[f][0]], b = c[faces[f][1]], d = c[faces[f][3]];
    const glm::vec3 n = glm::normalize(glm::cross(b - a, d - a));
    const uint32_t base = uint32_t(s.vertices.size());
    for (int k = 0; k < 4; ++k) s.vertices.push_back({c[faces[f][k]] * size, n, glm::vec2(0)});
    scene::Primitive p;
    p.firstIndex = uint32_t(s.indices.size());
    for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) s.indices.push_back(base + i);
    p.indexCount = 6;
    p.name = "face" + std::to_string(f);
    s.primitives.push_back(p);
  }
  for (const scene::Vertex& v : s.vertices) s.bounds.extend(v.position);
  // A camera inside, looking at a face.
  scene::Camera cam;
  cam.position = glm::vec3(0.5f * size);
  cam.forward = {0, 0, 1};
  s.cameras.push_back(cam);
  return s;
}

}  // namespace bounce::test
