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
#include <cmath>
#include <fstream>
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

// File access for the buffers and images a glTF names. Replaces tinygltf's own, which opens
// directories and other non-files and then tries to allocate their "size".
bool isRegularFile(const std::string& path, void*) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

std::string sameFilePath(const std::string& path, void*) { return path; }

bool readRegularFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void*) {
  constexpr uintmax_t kMaxFileSize = uintmax_t(1) << 31;  // tinygltf passes image sizes as int
  std::error_code ec;
  uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || !std::filesystem::is_regular_file(path, ec)) {
    if (err) *err += "not a readable file: " + path + "\n";
    return false;
  }
  if (size >= kMaxFileSize) {
    if (err) *err += "file larger than 2 GiB: " + path + "\n";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  out->resize(size_t(size));
  if (!in || (size > 0 && !in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size)))) {
    if (err) *err += "read error: " + path + "\n";
    return false;
  }
  return true;
}

bool refuseWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "bounce does not write glTF files\n";
  return false;
}

tinygltf::Model parseGltf(const GltfBytes& file, const std::filesystem::path& path,
                          EncodedImages& images, const LoadContext& ctx) {
  tinygltf::TinyGLTF parser;
  parser.SetImageLoader(keepEncodedImage, &images);
  parser.SetFsCallbacks({isRegularFile, sameFilePath, readRegularFile, refuseWrite, nullptr});
  tinygltf::Model model;
  std::string err, warn;
  std::string baseDir = path.parent_path().string();
  if (baseDir.empty()) baseDir = ".";
  bool ok = false;
  try {
    ok = file.binary ? parser.LoadBinaryFromMemory(&model, &err, &warn, file.bytes.data(),
                                                   unsigned(file.bytes.size()), baseDir)
                     : parser.LoadASCIIFromString(&model, &err, &warn,
                                                  reinterpret_cast<const char*>(file.bytes.data()),
                                                  unsigned(file.bytes.size()), baseDir);
  } catch (const std::exception& e) {  // e.g. bad_alloc for a hostile size
    ctx.fail("", std::string("invalid glTF: ") + e.what());
  }
  addLines(warn, "tinygltf: ", ctx);
  // tinygltf also reports problems it recovered from (e.g. a bad factor left at its default)
  // in `err` while succeeding: those are warnings.
  if (ok) addLines(err, "tinygltf: ", ctx);
  if (!ok) ctx.fail("", "invalid glTF: " + oneLine(err.empty() ? "unknown error" : err));
  return model;
}

Scene loadSceneOrThrow(const std::filesystem::path& gltfPath) {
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
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(world[c].x + world[c].y + world[c].z + world[c].w))
        ctx.fail(path, "the world transform overflows a float");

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

}  // namespace

Scene loadScene(const std::filesystem::path& gltfPath) {
  try {
    return loadSceneOrThrow(gltfPath);
  } catch (const std::bad_alloc&) {
    throw Error(gltfPath.string() + ": out of memory while loading");
  } catch (const std::length_error& e) {
    throw Error(gltfPath.string() + ": too large to load (" + e.what() + ")");
  }
}

}  // namespace bounce::scene
