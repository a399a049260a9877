#include "engine/scene/gltf_nodes.h"

#include "engine/scene/load_context.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <cmath>

namespace bounce::scene::detail {

std::vector<int> checkNodeGraph(const tinygltf::Model& model, const LoadContext& ctx) {
  const size_t count = model.nodes.size();
  std::vector<int> parent(count, -1);
  for (size_t n = 0; n < count; ++n) {
    const auto& children = model.nodes[n].children;
    for (size_t k = 0; k < children.size(); ++k) {
      int c = children[k];
      std::string path = indexed("nodes", n) + ".children[" + std::to_string(k) + "]";
      if (c < 0 || size_t(c) >= count)
        ctx.fail(path, "node " + std::to_string(c) + " does not exist (" + std::to_string(count) + " nodes)");
      if (size_t(c) == n) ctx.fail(path, "node cycle: the node is its own child");
      if (parent[size_t(c)] >= 0)
        ctx.fail(path, indexed("nodes", size_t(c)) + " already has parent " +
                           indexed("nodes", size_t(parent[size_t(c)])) +
                           " (a node may have only one parent)");
      parent[size_t(c)] = int(n);
    }
  }
  // With one parent each, a cycle is a parent chain that comes back to itself.
  enum : uint8_t { Unseen, OnChain, Done };
  std::vector<uint8_t> state(count, Unseen);
  std::vector<int> chain;
  for (size_t start = 0; start < count; ++start) {
    chain.clear();
    int n = int(start);
    while (n >= 0 && state[size_t(n)] == Unseen) {
      state[size_t(n)] = OnChain;
      chain.push_back(n);
      n = parent[size_t(n)];
    }
    if (n >= 0 && state[size_t(n)] == OnChain) {
      std::string cycle = indexed("nodes", size_t(n));
      int shown = 0;
      for (int m = parent[size_t(n)]; m != n; m = parent[size_t(m)])
        if (++shown <= 8) cycle += " -> " + indexed("nodes", size_t(m));
      if (shown > 8) cycle += " -> ... (" + std::to_string(shown - 8) + " more)";
      ctx.fail(indexed("nodes", size_t(n)), "node cycle (child -> parent): " + cycle + " -> " + indexed("nodes", size_t(n)));
    }
    for (int m : chain) state[size_t(m)] = Done;
  }
  return parent;
}

static bool allFinite(const std::vector<double>& v) {
  for (double x : v)
    if (!finiteAsFloat(x)) return false;
  return true;
}

glm::mat4 localTransform(const tinygltf::Node& node, const std::string& path, const LoadContext& ctx) {
  auto check = [&](const std::vector<double>& v, size_t n, const char* name) {
    if (!v.empty() && (v.size() != n || !allFinite(v)))
      ctx.fail(path + "." + name, "expected " + std::to_string(n) + " finite numbers, got " +
                                      std::to_string(v.size()));
  };
  check(node.matrix, 16, "matrix");
  check(node.translation, 3, "translation");
  check(node.rotation, 4, "rotation");
  check(node.scale, 3, "scale");
  if (!node.matrix.empty()) {
    glm::dmat4 m = glm::make_mat4(node.matrix.data());  // column-major, like glTF
    return glm::mat4(m);
  }
  glm::mat4 t(1), r(1), s(1);
  if (!node.translation.empty())
    t[3] = glm::vec4(float(node.translation[0]), float(node.translation[1]), float(node.translation[2]), 1);
  if (!node.rotation.empty()) {  // glTF quaternions are (x, y, z, w)
    glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    double len = glm::length(q);
    if (!(len > 1e-12)) ctx.fail(path + ".rotation", "quaternion has zero length");
    r = glm::mat4_cast(glm::quat(q / len));
  }
  if (!node.scale.empty())
    s = glm::scale(glm::mat4(1), glm::vec3(float(node.scale[0]), float(node.scale[1]), float(node.scale[2])));
  return t * r * s;
}

std::vector<int> sceneRoots(const tinygltf::Model& model, const std::vector<int>& parents,
                            const LoadContext& ctx) {
  if (model.scenes.empty()) {
    if (!model.nodes.empty())
      ctx.warn("scenes", "the file has no scenes; showing every node without a parent");
    std::vector<int> roots;
    for (size_t n = 0; n < parents.size(); ++n)
      if (parents[n] < 0) roots.push_back(int(n));
    return roots;
  }
  int index = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (size_t(index) >= model.scenes.size())
    ctx.fail("scene", "scene " + std::to_string(index) + " does not exist (" +
                          std::to_string(model.scenes.size()) + " scenes)");
  const std::vector<int>& roots = model.scenes[size_t(index)].nodes;
  for (size_t k = 0; k < roots.size(); ++k) {
    std::string path = indexed("scenes", size_t(index)) + ".nodes[" + std::to_string(k) + "]";
    int n = roots[k];
    if (n < 0 || size_t(n) >= model.nodes.size())
      ctx.fail(path, "node " + std::to_string(n) + " does not exist (" +
                         std::to_string(model.nodes.size()) + " nodes)");
    if (parents[size_t(n)] >= 0)
      ctx.fail(path, indexed("nodes", size_t(n)) + " is a scene root but also a child of " +
                         indexed("nodes", size_t(parents[size_t(n)])));
  }
  return roots;
}

}  // namespace bounce::scene::detail
