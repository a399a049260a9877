#include "engine/scene/gltf_meshes.h"

#include "engine/scene/area_light.h"
#include "engine/scene/gltf_accessors.h"
#include "engine/scene/gltf_materials.h"
#include "engine/scene/load_context.h"

#include <cmath>

namespace bounce::scene::detail {
namespace {

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// A hostile file can instance a big mesh many times; refuse before memory runs out
// (2^25 vertices are 1 GiB; Sponza has 184k).
constexpr size_t kMaxSceneVertices = size_t(1) << 25;
constexpr size_t kMaxSceneIndices = size_t(1) << 27;

// Triangles thinner than this (sin of the corner angle, squared) are treated as zero-area.
constexpr float kDegenerateSin2 = 1e-12f;

// Unit normal of a triangle, or nullopt when it has (near-)zero area.
std::optional<glm::vec3> faceNormal(glm::vec3 p0, glm::vec3 p1, glm::vec3 p2) {
  glm::vec3 e1 = p1 - p0, e2 = p2 - p0;
  glm::vec3 c = glm::cross(e1, e2);
  float c2 = glm::dot(c, c);
  if (!(c2 > kDegenerateSin2 * glm::dot(e1, e1) * glm::dot(e2, e2))) return std::nullopt;
  glm::vec3 n = c / std::sqrt(c2);
  if (!finite(n)) return std::nullopt;
  return n;
}

// Cofactor matrix = det(M) * inverse-transpose(M), defined even for singular M.
glm::mat3 cofactor(const glm::mat3& m) {
  return glm::mat3(glm::cross(m[1], m[2]), glm::cross(m[2], m[0]), glm::cross(m[0], m[1]));
}

const char* modeName(int mode) {
  switch (mode) {
    case TINYGLTF_MODE_POINTS: return "POINTS";
    case TINYGLTF_MODE_LINE: return "LINES";
    case TINYGLTF_MODE_LINE_LOOP: return "LINE_LOOP";
    case TINYGLTF_MODE_LINE_STRIP: return "LINE_STRIP";
    default: return "?";
  }
}

// Corner indices (3 per triangle) of a TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN list.
std::vector<uint32_t> triangleCorners(int mode, std::vector<uint32_t> list, const std::string& path,
                                      const LoadContext& ctx) {
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (list.size() % 3 != 0) {
      ctx.warn(path, std::to_string(list.size() % 3) +
                         " trailing vertices do not form a triangle and are ignored");
      list.resize(list.size() - list.size() % 3);
    }
    return list;
  }
  std::vector<uint32_t> out;
  if (list.size() < 3) return out;
  out.reserve((list.size() - 2) * 3);
  for (size_t i = 0; i + 2 < list.size(); ++i) {
    if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {  // spec 3.7.2.1: every other one is reversed
      bool odd = i % 2 == 1;
      out.insert(out.end(), {list[i + (odd ? 1 : 0)], list[i + (odd ? 0 : 1)], list[i + 2]});
    } else {  // fan
      out.insert(out.end(), {list[i + 1], list[i + 2], list[0]});
    }
  }
  return out;
}

uint32_t resolveMaterial(const tinygltf::Model& model, int material, const std::string& path,
                         Scene& scene, MeshLoadState& state, const LoadContext& ctx) {
  if (material < 0) {
    if (!state.defaultMaterial) {
      state.defaultMaterial = uint32_t(scene.materials.size());
      scene.materials.push_back(defaultMaterial());
    }
    return *state.defaultMaterial;
  }
  if (size_t(material) >= model.materials.size())
    ctx.fail(path + ".material", "material " + std::to_string(material) + " does not exist (" +
                                     std::to_string(model.materials.size()) + " materials)");
  return uint32_t(material);  // loadMaterials keeps the glTF order
}

void requireFinite(const std::vector<float>& values, size_t components, const std::string& path,
                   const LoadContext& ctx) {
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      ctx.fail(path, "element " + std::to_string(i / components) + " is not finite (NaN or Inf)");
}

std::string attributePath(const std::string& primitivePath, const char* name, int accessor) {
  return primitivePath + ".attributes." + name + " (accessor " + std::to_string(accessor) + ")";
}

}  // namespace

bool markedAsAreaLight(const tinygltf::Value& extras) {
  if (!extras.IsObject() || !extras.Has("bounce_area_light")) return false;
  const tinygltf::Value& flag = extras.Get("bounce_area_light");
  return flag.IsBool() && flag.Get<bool>();
}

void appendMeshInstance(const tinygltf::Model& model, const MeshInstance& instance, Scene& scene,
                        MeshLoadState& state, const LoadContext& ctx) {
  const tinygltf::Mesh& mesh = model.meshes[size_t(instance.mesh)];
  const std::string meshPath = indexed("meshes", size_t(instance.mesh));
  const glm::mat3 linear(instance.world);
  // A mirroring transform turns counter-clockwise into clockwise: flip to keep front faces.
  const bool flip = glm::determinant(linear) < 0;
  const glm::mat3 normalMatrix = cofactor(linear) * (flip ? -1.0f : 1.0f);

  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const tinygltf::Primitive& prim = mesh.primitives[pi];
    const std::string path = meshPath + ".primitives[" + std::to_string(pi) + "]";
    if (prim.mode >= TINYGLTF_MODE_POINTS && prim.mode <= TINYGLTF_MODE_LINE_STRIP) {
      ctx.warn(path, std::string("mode ") + modeName(prim.mode) + " has no area; primitive skipped");
      continue;
    }
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
        prim.mode != TINYGLTF_MODE_TRIANGLE_FAN)
      ctx.fail(path + ".mode", "unknown primitive mode " + std::to_string(prim.mode));
    if (!prim.targets.empty() && !state.warnedMorphTargets) {
      ctx.warn(path, "morph targets are ignored");
      state.warnedMorphTargets = true;
    }
    const uint32_t material = resolveMaterial(model, prim.material, path, scene, state, ctx);

    auto posIt = prim.attributes.find("POSITION");
    if (posIt == prim.attributes.end()) ctx.fail(path + ".attributes", "POSITION is missing");
    const std::string posPath = attributePath(path, "POSITION", posIt->second);
    std::vector<float> positions =
        readFloatAccessor(model, posIt->second, TINYGLTF_TYPE_VEC3, path + ".attributes.POSITION", ctx);
    requireFinite(positions, 3, posPath, ctx);
    const size_t n = positions.size() / 3;

    auto readOptional = [&](const char* name, int type, size_t components) {
      std::vector<float> values;
      auto it = prim.attributes.find(name);
      if (it == prim.attributes.end()) return values;
      values = readFloatAccessor(model, it->second, type, path + ".attributes." + name, ctx);
      if (values.size() / components != n)
        ctx.fail(attributePath(path, name, it->second),
                 "count " + std::to_string(values.size() / components) +
                     " differs from POSITION count " + std::to_string(n));
      requireFinite(values, components, attributePath(path, name, it->second), ctx);
      return values;
    };
    std::vector<float> normals = readOptional("NORMAL", TINYGLTF_TYPE_VEC3, 3);
    std::vector<float> uvs = readOptional("TEXCOORD_0", TINYGLTF_TYPE_VEC2, 2);

    std::vector<uint32_t> list;
    if (prim.indices >= 0) {
      list = readIndexAccessor(model, prim.indices, path + ".indices", ctx);
      for (size_t i = 0; i < list.size(); ++i)
        if (list[i] >= n)
          ctx.fail(path + ".indices (accessor " + std::to_string(prim.indices) + ")",
                   "index " + std::to_string(list[i]) + " at position " + std::to_string(i) +
                       " is out of range (" + std::to_string(n) + " vertices)");
    } else {
      list.resize(n);
      for (size_t i = 0; i < n; ++i) list[i] = uint32_t(i);
    }
    const std::vector<uint32_t> corners = triangleCorners(prim.mode, std::move(list), path, ctx);

    std::vector<glm::vec3> world(n);
    for (size_t i = 0; i < n; ++i) {
      world[i] = glm::vec3(instance.world * glm::vec4(positions[3 * i], positions[3 * i + 1],
                                                      positions[3 * i + 2], 1.0f));
      if (!finite(world[i]))
        ctx.fail(posPath, "vertex " + std::to_string(i) + " is not finite after the node transform");
    }
    auto uvOf = [&](uint32_t v) { return uvs.empty() ? glm::vec2(0) : glm::vec2(uvs[2 * v], uvs[2 * v + 1]); };

    const size_t firstIndex = scene.indices.size();
    const size_t firstVertex = scene.vertices.size();
    if (firstVertex + (normals.empty() ? corners.size() : n) > kMaxSceneVertices ||
        firstIndex + corners.size() > kMaxSceneIndices)
      ctx.fail(path, "the scene would exceed " + std::to_string(kMaxSceneVertices) + " vertices or " +
                         std::to_string(kMaxSceneIndices) + " indices");
    size_t dropped = 0;
    if (normals.empty()) {
      // Spec 3.7.2.1: without normals, flat normals; each triangle gets its own vertices.
      scene.vertices.reserve(firstVertex + corners.size());
      for (size_t t = 0; t + 2 < corners.size(); t += 3) {
        uint32_t c[3] = {corners[t], corners[t + (flip ? 2 : 1)], corners[t + (flip ? 1 : 2)]};
        auto nrm = faceNormal(world[c[0]], world[c[1]], world[c[2]]);
        if (!nrm) { ++dropped; continue; }
        for (uint32_t v : c) {
          scene.indices.push_back(uint32_t(scene.vertices.size()));
          scene.vertices.push_back({world[v], *nrm, uvOf(v)});
        }
      }
    } else {
      scene.vertices.resize(firstVertex + n);
      std::vector<uint32_t> zeroNormals;  // supplied normals with no direction
      for (size_t i = 0; i < n; ++i) {
        glm::vec3 nrm = normalMatrix * glm::vec3(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
        float len = glm::length(nrm);
        if (len > 1e-20f && std::isfinite(len)) nrm /= len;
        else zeroNormals.push_back(uint32_t(i)), nrm = glm::vec3(0);
        scene.vertices[firstVertex + i] = {world[i], nrm, uvOf(uint32_t(i))};
      }
      for (size_t t = 0; t + 2 < corners.size(); t += 3) {
        uint32_t c[3] = {corners[t], corners[t + (flip ? 2 : 1)], corners[t + (flip ? 1 : 2)]};
        if (!faceNormal(world[c[0]], world[c[1]], world[c[2]])) { ++dropped; continue; }
        for (uint32_t v : c) scene.indices.push_back(uint32_t(firstVertex + v));
      }
      if (!zeroNormals.empty()) {
        // Area-weighted normals of the kept triangles around each such vertex.
        std::vector<glm::vec3> sum(n, glm::vec3(0));
        for (size_t k = firstIndex; k < scene.indices.size(); k += 3) {
          const uint32_t* c = &scene.indices[k];
          glm::vec3 areaNormal = glm::cross(scene.vertices[c[1]].position - scene.vertices[c[0]].position,
                                            scene.vertices[c[2]].position - scene.vertices[c[0]].position);
          for (int j = 0; j < 3; ++j) sum[c[j] - firstVertex] += areaNormal;
        }
        for (uint32_t v : zeroNormals) {
          float len = glm::length(sum[v]);
          scene.vertices[firstVertex + v].normal =
              len > 0 && std::isfinite(len) ? sum[v] / len : glm::vec3(0, 1, 0);
        }
        state.repairedNormals += zeroNormals.size();
      }
    }
    for (size_t v = firstVertex; v < scene.vertices.size(); ++v) scene.bounds.extend(scene.vertices[v].position);
    scene.droppedDegenerateTriangles += uint32_t(dropped);

    const size_t indexCount = scene.indices.size() - firstIndex;
    const std::string name = (mesh.name.empty() ? meshPath : mesh.name) + "/" + std::to_string(pi);
    if (instance.areaLight || markedAsAreaLight(prim.extras)) {
      std::string why;
      auto light = areaLightFromQuad(scene.vertices.data(), scene.indices.data() + firstIndex,
                                     indexCount, scene.materials[material].emissive, &why);
      if (!light) ctx.fail(path, "marked as bounce_area_light, but " + why);
      light->name = instance.nodeName.empty() ? name : instance.nodeName;
      scene.lights.push_back(*light);
    }
    if (indexCount == 0) continue;
    Primitive out;
    out.firstIndex = uint32_t(firstIndex);
    out.indexCount = uint32_t(indexCount);
    out.material = material;
    out.name = name;
    out.areaLight = instance.areaLight || markedAsAreaLight(prim.extras);
    scene.primitives.push_back(std::move(out));
  }
}

}  // namespace bounce::scene::detail
