// loadScene(): read and pre-check the file, let tinygltf parse it, then validate and convert
// what bounce uses (see scene.h for the supported subset and the error format).
#include "engine/scene/gltf_container.h"
#include "engine/scene/gltf_images.h"
#include "engine/scene/gltf_materials.h"
#include "engine/scene/gltf_meshes.h"
#include "engine/scene/gltf_nodes.h"
#include "engine/scene/gltf_punctual.h"
#include "engine/scene/load_context.h"
#include "engine/scene/scene.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <sstream>

namespace bounce::scene {
namespace {

using namespace detail;

// Extensions whose meaning bounce implements (or may ignore without changing the image).
bool supportedRequiredExtension(const std::string& name) {
  return name == "KHR_lights_punctual" || name == "KHR_materials_emissive_strength" ||
         name == "KHR_mesh_quantization" || name == "KHR_texture_transform";
}

void checkExtensions(const tinygltf::Model& model, const LoadContext& ctx) {
  for (size_t i = 0; i < model.extensionsRequired.size(); ++i) {
    const std::string& name = model.extensionsRequired[i];
    if (!supportedRequiredExtension(name))
      ctx.fail(indexed("extensionsRequired", i), "required extension '" + name + "' is not supported");
  }
}

// tinygltf's messages can quote a whole data URI: keep them to one readable line.
std::string oneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  std::replace(text.begin(), text.end(), '\n', ' ');
  constexpr size_t kMaxLength = 400;
  if (text.size() > kMaxLength) text = text.substr(0, kMaxLength) + "...";
  return text;
}

void addLines(const std::string& text, const std::string& prefix, const LoadContext& ctx) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) ctx.warn("", prefix + oneLine(line));
}

tinygltf::Model parseGltf(const GltfBytes& file, const std::filesystem::path& path,
                          EncodedImages& images, const LoadContext& ctx) {
  tinygltf::TinyGLTF parser;
  parser.SetImageLoader(keepEncodedImage, &images);
  tinygltf::Model model;
  std::string err, warn;
  std::string baseDir = path.parent_path().string();
  if (baseDir.empty()) baseDir = ".";
  bool ok = file.binary
                ? parser.LoadBinaryFromMemory(&model, &err, &warn, file.bytes.data(),
                                              unsigned(file.bytes.size()), baseDir)
                : parser.LoadASCIIFromString(&model, &err, &warn,
                                             reinterpret_cast<const char*>(file.bytes.data()),
                                             unsigned(file.bytes.size()), baseDir);
  addLines(warn, "tinygltf: ", ctx);
  // tinygltf also reports problems it recovered from (e.g. a bad factor left at its default)
  // in `err` while succeeding: those are warnings.
  if (ok) addLines(err, "tinygltf: ", ctx);
  if (!ok) ctx.fail("", "invalid glTF: " + oneLine(err.empty() ? "unknown error" : err));
  return model;
}

}  // namespace

Scene loadScene(const std::filesystem::path& gltfPath) {
  Scene scene;
  scene.source = gltfPath;
  LoadContext ctx{gltfPath.string(), &scene.warnings};

  GltfBytes file = readGltfBytes(gltfPath, ctx);
  EncodedImages images;
  tinygltf::Model model = parseGltf(file, gltfPath, images, ctx);
  file = {};  // tinygltf copied what it needs

  checkExtensions(model, ctx);
  if (!model.animations.empty()) ctx.warn("animations", "animations are ignored");
  if (!model.skins.empty()) ctx.warn("skins", "skins are ignored");
  loadMaterials(model, images, scene, ctx);

  const std::vector<int> parents = checkNodeGraph(model, ctx);
  struct Pending {
    int node;
    glm::mat4 parentWorld;
  };
  std::vector<Pending> stack;  // explicit stack: deep hierarchies must not overflow ours
  // Pushed in reverse so that nodes are visited depth-first in file order.
  const std::vector<int> roots = sceneRoots(model, parents, ctx);
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, glm::mat4(1)});
  std::vector<bool> visited(model.nodes.size(), false);
  MeshLoadState meshState;
  while (!stack.empty()) {
    Pending p = stack.back();
    stack.pop_back();
    const tinygltf::Node& node = model.nodes[size_t(p.node)];
    const std::string path = indexed("nodes", size_t(p.node));
    if (visited[size_t(p.node)]) ctx.fail(path, "listed more than once as a scene root");
    visited[size_t(p.node)] = true;
    const glm::mat4 world = p.parentWorld * localTransform(node, path, ctx);

    if (node.mesh >= 0 || node.mesh < -1) {
      if (size_t(node.mesh) >= model.meshes.size())
        ctx.fail(path + ".mesh", "mesh " + std::to_string(node.mesh) + " does not exist (" +
                                     std::to_string(model.meshes.size()) + " meshes)");
      MeshInstance instance{node.mesh, world, markedAsAreaLight(node.extras), node.name};
      appendMeshInstance(model, instance, scene, meshState, ctx);
    }
    if (node.camera != -1)
      if (auto camera = placeCamera(model, node.camera, world, path, ctx)) scene.cameras.push_back(*camera);
    if (auto light = placePunctualLight(model, node, world, path, ctx)) scene.lights.push_back(*light);
    for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.push_back({*it, world});
  }

  if (scene.droppedDegenerateTriangles > 0)
    ctx.warn("meshes", std::to_string(scene.droppedDegenerateTriangles) + " zero-area triangles dropped");
  if (meshState.repairedNormals > 0)
    ctx.warn("meshes", std::to_string(meshState.repairedNormals) +
                           " zero-length normals replaced by area-weighted face normals");
  if (scene.indices.empty()) ctx.fail("", "the scene contains no triangles");
  return scene;
}

}  // namespace bounce::scene
