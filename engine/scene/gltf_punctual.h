#pragma once
// Cameras (glTF 2.0 section 3.10) and KHR_lights_punctual lights placed by their nodes.
// https://github.com/KhronosGroup/glTF/tree/main/extensions/2.0/Khronos/KHR_lights_punctual
#include "engine/scene/scene.h"

#include <tiny_gltf.h>

#include <optional>
#include <string>

namespace bounce::scene::detail {

struct LoadContext;

// The camera `index` seen from a node with transform `world`; nullopt (with a warning) for
// orthographic cameras, which bounce does not support.
std::optional<Camera> placeCamera(const tinygltf::Model& model, int index, const glm::mat4& world,
                                  const std::string& nodePath, const LoadContext& ctx);

// The KHR_lights_punctual light a node references, if any.
std::optional<Light> placePunctualLight(const tinygltf::Model& model, const tinygltf::Node& node,
                                        const glm::mat4& world, const std::string& nodePath,
                                        const LoadContext& ctx);

}  // namespace bounce::scene::detail
