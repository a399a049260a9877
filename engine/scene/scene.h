#pragma once
// The scene as the rest of bounce sees it: one world-space triangle list with materials,
// decoded base-colour textures, lights and cameras, loaded from glTF 2.0
// (Khronos glTF 2.0 specification, https://registry.khronos.org/glTF/specs/2.0/glTF-2.0.html).
//
// What loadScene() does with the parts of glTF it meets:
//  - Primitives: TRIANGLES are loaded; TRIANGLE_STRIP and TRIANGLE_FAN are converted to
//    triangle lists; POINTS and LINES* carry no area for radiosity and are SKIPPED with a
//    warning naming the mesh and primitive. Indexed and non-indexed, u8/u16/u32 indices,
//    any accessor component type (float, normalized or plain integers as in
//    KHR_mesh_quantization), sparse accessors.
//  - Missing NORMAL: flat normals (the spec's rule); the primitive is de-indexed for that.
//  - Zero-area triangles are dropped (never NaN normals); their count is one warning.
//    Zero-length supplied normals are replaced by area-weighted face normals (warning).
//  - Node hierarchy (matrix or TRS), instancing; a negative-determinant transform flips the
//    winding so front faces stay counter-clockwise. Scene: `scene` or 0; without scenes,
//    every parentless node. Skins, animations and morph targets are ignored (warning).
//  - Perspective cameras; orthographic cameras are skipped with a warning.
//  - KHR_lights_punctual (point, spot, directional), KHR_materials_emissive_strength,
//    KHR_mesh_quantization. KHR_texture_transform is ignored with a warning. Any other
//    extension in extensionsRequired is an error.
//  - Base-colour textures are decoded to RGBA8 (sRGB-encoded, as stored). A missing or
//    undecodable image is a warning naming the file and the material; the material then
//    uses its factor alone.
//  - Area lights: a primitive, or every primitive of a node, with extras
//    {"bounce_area_light": true} must be a planar parallelogram (two triangles) with an
//    emissive material; it becomes a Light of type Area and stays in the triangle list.
//
// Errors (bad or hostile input) throw bounce::Error as
//   "<file>: <element, e.g. meshes[2].primitives[0].attributes.POSITION (accessor 5)>: <problem>".
// Warnings go to Scene::warnings and to stderr in the same form.
#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace bounce::scene {

struct Vertex {
  glm::vec3 position;  // world space (node transforms applied)
  glm::vec3 normal;    // world space, unit length (inverse-transpose of the node transform)
  glm::vec2 uv;        // TEXCOORD_0 ((0,0) = first texel of Texture::rgba8), (0,0) when absent
};

struct Texture {
  std::string name;  // image uri, or "image[3]" for embedded images
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba8;  // width * height * 4, rows top to bottom, sRGB-encoded colour
};

enum class AlphaMode { Opaque, Mask, Blend };

struct Material {
  std::string name;
  glm::vec4 baseColorFactor{1};  // linear
  int baseColorTexture = -1;     // index into Scene::textures, -1: none
  glm::vec3 emissive{0};         // emissiveFactor * KHR_materials_emissive_strength (linear radiance)
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;
  bool doubleSided = false;
  // Linear baseColorFactor * mean linear texture colour (sRGB decoded), alpha-weighted for
  // MASK and BLEND materials; clamped to [0,1]. The flat albedo radiosity uses per patch.
  glm::vec3 meanAlbedo{1};
};

// A contiguous range of Scene::indices drawn with one material: one per glTF primitive per
// node instance.
struct Primitive {
  uint32_t firstIndex = 0, indexCount = 0;
  uint32_t material = 0;  // index into Scene::materials
  std::string name;       // "<mesh name or meshes[i]>/<primitive index>"
  // The emitter of an Area light in Scene::lights: its direct light is shaded analytically,
  // so radiosity must not count its emission a second time.
  bool areaLight = false;
};

enum class LightType { Point, Spot, Directional, Area };

struct Light {
  LightType type = LightType::Point;
  std::string name;
  glm::vec3 color{1};
  float intensity = 1;  // glTF: point/spot candela, directional lux; used as linear radiometric 1:1
  glm::vec3 position{0};
  glm::vec3 direction{0, 0, -1};  // world; where the light travels (node -Z)
  float range = 0;                // 0: infinite
  float innerConeAngle = 0, outerConeAngle = 0.785398f;  // spot, radians
  // Area: position = centre, direction = emitting normal, extentU/V = half-edge vectors
  // (corners = position +- extentU +- extentV), color * intensity = radiance.
  glm::vec3 extentU{0}, extentV{0};

  float area() const { return 4.0f * glm::length(glm::cross(extentU, extentV)); }
  bool operator==(const Light&) const = default;
};

struct Camera {
  std::string name;
  glm::vec3 position{0}, forward{0, 0, -1}, up{0, 1, 0};  // world; forward and up orthonormal
  float yfov = 0.8f;   // radians
  float aspect = 0;    // 0: use the viewport's
  float znear = 0.01f;
  float zfar = 0;      // 0: infinite (or derived from the bounds by the user)
};

struct Bounds {
  glm::vec3 min{std::numeric_limits<float>::infinity()};
  glm::vec3 max{-std::numeric_limits<float>::infinity()};

  void extend(const glm::vec3& p) { min = glm::min(min, p); max = glm::max(max, p); }
  void extend(const Bounds& b) { min = glm::min(min, b.min); max = glm::max(max, b.max); }
  bool empty() const { return !(min.x <= max.x && min.y <= max.y && min.z <= max.z); }
  glm::vec3 size() const { return empty() ? glm::vec3(0) : max - min; }
  glm::vec3 centre() const { return empty() ? glm::vec3(0) : 0.5f * (min + max); }
  float diagonal() const { return glm::length(size()); }
};

struct Scene {
  std::filesystem::path source;  // the file it came from; empty for one built in code
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;  // one shared triangle list, 3 per triangle
  std::vector<Primitive> primitives;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Light> lights;
  std::vector<Camera> cameras;
  Bounds bounds;                      // of all vertices
  std::vector<std::string> warnings;  // also printed to stderr while loading
  uint32_t droppedDegenerateTriangles = 0;  // zero-area triangles left out of `indices`

  size_t triangleCount() const { return indices.size() / 3; }
};

// Loads a .gltf or .glb file (told apart by content, not extension). Throws bounce::Error.
Scene loadScene(const std::filesystem::path& gltfPath);

// content/cornell-box.gltf: the Cornell Box in millimetres (see content/make_cornell_box.py).
std::filesystem::path builtinCornellBoxPath();

// Stable 64-bit content hash of what lighting depends on: geometry, primitive ranges,
// materials (factors, emission, mean albedo, alpha mode) and lights. Names, textures'
// pixels beyond their mean, cameras and warnings are not part of it. Keys bake files.
uint64_t hashScene(const Scene& scene);

}  // namespace bounce::scene
