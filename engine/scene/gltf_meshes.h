#pragma once
// glTF mesh primitives -> the scene's shared world-space triangle list (see scene.h for what
// is loaded, converted, skipped or rejected).
#include "engine/scene/scene.h"

#include <tiny_gltf.h>

#include <optional>
#include <string>

namespace bounce::scene::detail {

struct LoadContext;

// One node's use of a mesh.
struct MeshInstance {
  int mesh = -1;             // index into model.meshes, checked by the caller
  glm::mat4 world{1};        // the node's world transform
  bool areaLight = false;    // node extras mark every primitive as an area light
  std::string nodeName;      // for names of primitives and lights
};

// What several primitives share while loading, reported once at the end.
struct MeshLoadState {
  std::optional<uint32_t> defaultMaterial;  // index of the appended default, once needed
  size_t repairedNormals = 0;               // zero-length supplied normals replaced
  bool warnedMorphTargets = false;
};

void appendMeshInstance(const tinygltf::Model& model, const MeshInstance& instance, Scene& scene,
                        MeshLoadState& state, const LoadContext& ctx);

// extras {"bounce_area_light": true}
bool markedAsAreaLight(const tinygltf::Value& extras);

}  // namespace bounce::scene::detail
