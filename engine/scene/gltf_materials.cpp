#include "engine/scene/gltf_materials.h"

#include "engine/scene/gltf_accessors.h"
#include "engine/scene/load_context.h"

#include <cmath>
#include <map>

namespace bounce::scene::detail {
namespace {

bool allFinite(const std::vector<double>& v) {
  for (double x : v)
    if (!finiteAsFloat(x)) return false;
  return true;
}

glm::vec4 readFactor(const std::vector<double>& v, size_t n, const std::string& path,
                     const LoadContext& ctx) {
  if (v.size() != n || !allFinite(v))
    ctx.fail(path, "expected " + std::to_string(n) + " finite numbers, got " +
                       std::to_string(v.size()) + (allFinite(v) ? "" : " (not all finite)"));
  glm::vec4 out(1);
  for (size_t i = 0; i < n; ++i) out[int(i)] = float(v[i]);
  return out;
}

float emissiveStrength(const tinygltf::Material& m, const std::string& path, const LoadContext& ctx) {
  auto it = m.extensions.find("KHR_materials_emissive_strength");
  if (it == m.extensions.end()) return 1.0f;
  const tinygltf::Value& ext = it->second;
  if (!ext.IsObject() || !ext.Has("emissiveStrength")) return 1.0f;  // the default is 1
  const tinygltf::Value& s = ext.Get("emissiveStrength");
  double strength = s.IsNumber() ? s.GetNumberAsDouble() : -1.0;
  if (!finiteAsFloat(strength) || strength < 0)
    ctx.fail(path + ".extensions.KHR_materials_emissive_strength.emissiveStrength",
             "must be a finite number >= 0");
  return float(strength);
}

AlphaMode alphaMode(const std::string& mode, const std::string& path, const LoadContext& ctx) {
  if (mode == "OPAQUE" || mode.empty()) return AlphaMode::Opaque;
  if (mode == "MASK") return AlphaMode::Mask;
  if (mode == "BLEND") return AlphaMode::Blend;
  ctx.warn(path + ".alphaMode", "unknown mode '" + mode + "', treated as OPAQUE");
  return AlphaMode::Opaque;
}

// Base-colour image of material `m`, or -1 (with a warning where the file asks for one that
// cannot be used).
int baseColorImage(const tinygltf::Model& model, const tinygltf::Material& m,
                   const std::string& path, const LoadContext& ctx) {
  const tinygltf::TextureInfo& info = m.pbrMetallicRoughness.baseColorTexture;
  if (info.index < 0) return -1;
  std::string infoPath = path + ".pbrMetallicRoughness.baseColorTexture";
  if (size_t(info.index) >= model.textures.size())
    ctx.fail(infoPath, "texture " + std::to_string(info.index) + " does not exist (" +
                           std::to_string(model.textures.size()) + " textures)");
  if (info.texCoord != 0)
    ctx.warn(infoPath, "uses TEXCOORD_" + std::to_string(info.texCoord) +
                           "; bounce reads TEXCOORD_0 only");
  if (info.extensions.count("KHR_texture_transform"))
    ctx.warn(infoPath, "KHR_texture_transform is ignored");
  int source = model.textures[size_t(info.index)].source;
  if (source < 0) {
    ctx.warn(infoPath, "texture " + std::to_string(info.index) +
                           " has no source image bounce can read; using baseColorFactor");
    return -1;
  }
  if (size_t(source) >= model.images.size())
    ctx.fail(indexed("textures", size_t(info.index)) + ".source",
             "image " + std::to_string(source) + " does not exist (" +
                 std::to_string(model.images.size()) + " images)");
  return source;
}

}  // namespace

Material defaultMaterial() {
  Material m;
  m.name = "default";
  return m;
}

void loadMaterials(const tinygltf::Model& model, const EncodedImages& images, Scene& scene,
                   const LoadContext& ctx) {
  struct Decoded {
    int texture = -1;  // index into Scene::textures, -1: unusable
    std::string why;   // reason when unusable
  };
  std::map<int, Decoded> decodedImages;  // by image index
  scene.materials.reserve(model.materials.size());
  for (size_t i = 0; i < model.materials.size(); ++i) {
    const tinygltf::Material& gm = model.materials[i];
    std::string path = indexed("materials", i);
    std::string label = gm.name.empty() ? path : path + " '" + gm.name + "'";
    Material m;
    m.name = gm.name.empty() ? path : gm.name;
    m.baseColorFactor = readFactor(gm.pbrMetallicRoughness.baseColorFactor, 4,
                                   path + ".pbrMetallicRoughness.baseColorFactor", ctx);
    glm::vec4 clamped = glm::clamp(m.baseColorFactor, 0.0f, 1.0f);
    if (clamped != m.baseColorFactor)
      ctx.warn(path + ".pbrMetallicRoughness.baseColorFactor", "clamped to [0,1]");
    m.baseColorFactor = clamped;
    glm::vec3 emissiveFactor = glm::vec3(readFactor(gm.emissiveFactor, 3, path + ".emissiveFactor", ctx));
    if (glm::any(glm::lessThan(emissiveFactor, glm::vec3(0))))
      ctx.fail(path + ".emissiveFactor", "must not be negative");
    m.emissive = emissiveFactor * emissiveStrength(gm, path, ctx);
    if (!std::isfinite(m.emissive.r + m.emissive.g + m.emissive.b))
      ctx.fail(path + ".extensions.KHR_materials_emissive_strength", "emission overflows a float");
    m.alphaMode = alphaMode(gm.alphaMode, path, ctx);
    if (!finiteAsFloat(gm.alphaCutoff) || gm.alphaCutoff < 0)
      ctx.fail(path + ".alphaCutoff", "must be a finite number >= 0");
    m.alphaCutoff = float(gm.alphaCutoff);
    m.doubleSided = gm.doubleSided;

    glm::vec3 textureMean(1);
    int image = baseColorImage(model, gm, path, ctx);
    if (image >= 0) {
      auto found = decodedImages.find(image);
      if (found == decodedImages.end()) {
        const tinygltf::Image& gi = model.images[size_t(image)];
        Texture t;
        t.name = gi.uri.empty() ? indexed("image", size_t(image)) : gi.uri;
        Decoded d;
        bool ok = false;
        if (gi.bufferView >= 0) {
          ByteSpan bytes = bufferViewBytes(model, gi.bufferView, indexed("images", size_t(image)), ctx);
          ok = decodeImage(bytes.data, bytes.size, &t, &d.why);
        } else if (size_t(image) < images.byImage.size() && !images.byImage[size_t(image)].empty()) {
          const auto& bytes = images.byImage[size_t(image)];
          ok = decodeImage(bytes.data(), bytes.size(), &t, &d.why);
        } else {
          d.why = "file missing or unreadable";
        }
        d.why = "image " + std::to_string(image) + " '" + t.name + "': " + d.why;
        if (ok) {
          d.texture = int(scene.textures.size());
          scene.textures.push_back(std::move(t));
        }
        found = decodedImages.emplace(image, std::move(d)).first;
      }
      if (found->second.texture < 0)
        ctx.warn(label + ".pbrMetallicRoughness.baseColorTexture",
                 found->second.why + "; using baseColorFactor");
      m.baseColorTexture = found->second.texture;
      if (m.baseColorTexture >= 0)
        textureMean = meanLinearColour(scene.textures[size_t(m.baseColorTexture)],
                                       m.alphaMode != AlphaMode::Opaque);
    }
    m.meanAlbedo = glm::clamp(glm::vec3(m.baseColorFactor) * textureMean, 0.0f, 1.0f);
    scene.materials.push_back(std::move(m));
  }
}

}  // namespace bounce::scene::detail
