#include "engine/scene/scene.h"

#include <cstring>

namespace bounce::scene {

std::filesystem::path builtinCornellBoxPath() {
  return std::filesystem::path(BOUNCE_CONTENT_DIR) / "cornell-box.gltf";
}

namespace {

// FNV-1a, 64-bit (Fowler, Noll, Vo): simple, stable across platforms and runs.
struct Hasher {
  uint64_t h = 14695981039346656037ull;
  void bytes(const void* data, size_t size) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  template <typename T>
  void value(const T& v) {
    bytes(&v, sizeof(T));
  }
  void f(float x) { value(x == 0.0f ? 0.0f : x); }  // -0 and +0 hash alike
  void v3(glm::vec3 v) { f(v.x), f(v.y), f(v.z); }
};

}  // namespace

uint64_t hashScene(const Scene& scene) {
  Hasher h;
  h.value(uint64_t(scene.vertices.size()));
  for (const Vertex& v : scene.vertices) h.v3(v.position), h.v3(v.normal), h.f(v.uv.x), h.f(v.uv.y);
  h.value(uint64_t(scene.indices.size()));
  h.bytes(scene.indices.data(), scene.indices.size() * sizeof(uint32_t));
  h.value(uint64_t(scene.primitives.size()));
  for (const Primitive& p : scene.primitives) h.value(p.firstIndex), h.value(p.indexCount), h.value(p.material), h.value(uint32_t(p.areaLight));
  h.value(uint64_t(scene.materials.size()));
  for (const Material& m : scene.materials) {
    h.v3(glm::vec3(m.baseColorFactor)), h.f(m.baseColorFactor.a), h.v3(m.emissive), h.v3(m.meanAlbedo);
    h.value(int(m.alphaMode)), h.f(m.alphaCutoff), h.value(uint8_t(m.doubleSided));
  }
  h.value(uint64_t(scene.lights.size()));
  for (const Light& l : scene.lights) {
    h.value(int(l.type)), h.v3(l.color), h.f(l.intensity), h.v3(l.position), h.v3(l.direction);
    h.f(l.range), h.f(l.innerConeAngle), h.f(l.outerConeAngle), h.v3(l.extentU), h.v3(l.extentV);
  }
  return h.h;
}

}  // namespace bounce::scene
