#pragma once
// The node hierarchy: checks tinygltf 2.7 does not make (child indices in range, at most one
// parent per node, no cycles), local transforms (matrix or TRS, glTF 2.0 section 3.5.3) and
// the roots of the scene to show.
#include <tiny_gltf.h>

#include <glm/glm.hpp>

#include <string>
#include <vector>

namespace bounce::scene::detail {

struct LoadContext;

// Parent of every node (-1: none); throws on bad child indices, two parents or cycles.
std::vector<int> checkNodeGraph(const tinygltf::Model& model, const LoadContext& ctx);

// The node's transform relative to its parent.
glm::mat4 localTransform(const tinygltf::Node& node, const std::string& path, const LoadContext& ctx);

// Root nodes of `scene` (or scene 0); without scenes, every parentless node (warning).
std::vector<int> sceneRoots(const tinygltf::Model& model, const std::vector<int>& parents,
                            const LoadContext& ctx);

}  // namespace bounce::scene::detail
