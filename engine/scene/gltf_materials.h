#pragma once
// glTF materials -> bounce materials: base colour (factor, texture, mean albedo), emission
// (emissiveFactor * KHR_materials_emissive_strength), alpha mode, double-sidedness.
// Only what diffuse global illumination uses is read; metallic/roughness, normal and
// occlusion maps are ignored.
#include "engine/scene/gltf_images.h"
#include "engine/scene/scene.h"

#include <tiny_gltf.h>

namespace bounce::scene::detail {

struct LoadContext;

// Fills scene.materials (same order as model.materials) and scene.textures (the decoded
// base-colour images those materials use, each image once).
void loadMaterials(const tinygltf::Model& model, const EncodedImages& images, Scene& scene,
                   const LoadContext& ctx);

// Material for primitives that name none: white, opaque; appended on first use.
Material defaultMaterial();

}  // namespace bounce::scene::detail
