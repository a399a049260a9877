// Valid glTF features: transforms, component types, topologies, sparse accessors, scenes,
// cameras, lights, materials, textures, GLB, area lights and the scene hash.
#include "engine/error.h"
#include "engine/scene/scene.h"
#include "tests/unit/scene_fixture.h"

#include <cmath>

using namespace scene_test;
using namespace bounce::scene;

namespace {

void expectNear(glm::vec3 a, glm::vec3 b, float tol = 1e-5f) {
  EXPECT_LE(glm::length(a - b), tol) << "(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", " << b.y
                                     << ", " << b.z << ")";
}

glm::vec3 geometricNormal(const Scene& s, size_t triangle) {
  const glm::vec3& p0 = s.vertices[s.indices[3 * triangle]].position;
  const glm::vec3& p1 = s.vertices[s.indices[3 * triangle + 1]].position;
  const glm::vec3& p2 = s.vertices[s.indices[3 * triangle + 2]].position;
  return glm::normalize(glm::cross(p1 - p0, p2 - p0));
}

bool hasVertexAt(const Scene& s, glm::vec3 p) {
  for (const Vertex& v : s.vertices)
    if (glm::length(v.position - p) < 1e-5f) return true;
  return false;
}

TEST(SceneLoad, NodeHierarchyWithTrs) {
  TempDir dir;
  GltfBuilder b;
  int mesh = b.addMesh({{"attributes", {{"POSITION", b.addVec3(quadPositions())}}}, {"indices", b.addIndices(quadIndices())}});
  float h = std::sqrt(0.5f);
  int child = b.addNode({{"mesh", mesh}, {"rotation", {0, 0, h, h}}, {"scale", {2, 2, 2}}}, false);
  b.addNode({{"translation", {10, 0, 0}}, {"children", {child}}});
  Scene s = loadScene(b.write(dir));
  ASSERT_EQ(s.triangleCount(), 2u);
  // (1,0,0) -> scale 2 -> rotate 90 deg about Z -> translate
  EXPECT_TRUE(hasVertexAt(s, {10, 2, 0}));
  EXPECT_TRUE(hasVertexAt(s, {8, 2, 0}));
  expectNear(s.bounds.min, {8, 0, 0});
  expectNear(s.bounds.max, {10, 2, 0});
  for (const Vertex& v : s.vertices) expectNear(v.normal, {0, 0, 1});  // computed flat normals
}

TEST(SceneLoad, MatrixNodeAndInstancing) {
  TempDir dir;
  GltfBuilder b;
  int mesh = b.addMesh({{"attributes", {{"POSITION", b.addVec3(quadPositions())}}}, {"indices", b.addIndices(quadIndices())}});
  b.addNode({{"mesh", mesh}, {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1}}});
  b.addNode({{"mesh", mesh}});
  Scene s = loadScene(b.write(dir));
  EXPECT_EQ(s.triangleCount(), 4u);
  EXPECT_EQ(s.primitives.size(), 2u);
  expectNear(s.bounds.min, {0, 0, 0});
  expectNear(s.bounds.max, {1, 1, 5});
}

TEST(SceneLoad, MirroringTransformKeepsFrontFaces) {
  for (bool suppliedNormals : {false, true}) {
    TempDir dir;
    GltfBuilder b;
    json attributes = {{"POSITION", b.addVec3(quadPositions())}};
    if (suppliedNormals) attributes["NORMAL"] = b.addVec3(std::vector<glm::vec3>(4, {0, 0, 1}));
    int mesh = b.addMesh({{"attributes", attributes}, {"indices", b.addIndices(quadIndices())}});
    b.addNode({{"mesh", mesh}, {"scale", {-1, 1, 1}}});
    Scene s = loadScene(b.write(dir));
    ASSERT_EQ(s.triangleCount(), 2u);
    for (size_t t = 0; t < 2; ++t) expectNear(geometricNormal(s, t), {0, 0, 1});
    for (const Vertex& v : s.vertices) expectNear(v.normal, {0, 0, 1});
  }
}

TEST(SceneLoad, NormalsUseTheInverseTranspose) {
  TempDir dir;
  GltfBuilder b;
  glm::vec3 n = glm::normalize(glm::vec3(1, 1, 0));
  std::vector<glm::vec3> pos = {{1, 0, 0}, {0, 1, 0}, {0, 1, 1}};
  int mesh = b.addMesh({{"attributes", {{"POSITION", b.addVec3(pos)}, {"NORMAL", b.addVec3({n, n, n})}}}});
  b.addNode({{"mesh", mesh}, {"scale", {2, 1, 1}}});
  Scene s = loadScene(b.write(dir));
  ASSERT_EQ(s.triangleCount(), 1u);
  glm::vec3 expected = glm::normalize(glm::vec3(0.5f, 1, 0));  // still perpendicular to the plane
  for (const Vertex& v : s.vertices) expectNear(v.normal, expected);
  expectNear(geometricNormal(s, 0), expected);
}

TEST(SceneLoad, IndexComponentTypes) {
  uint64_t firstHash = 0;
  for (int type : {kUByte, kUShort, kUInt}) {
    TempDir dir;
    GltfBuilder b;
    int mesh = b.addMesh({{"attributes", {{"POSITION", b.addVec3(quadPositions())}}}, {"indices", b.addIndices(quadIndices(), type)}});
    b.addNode({{"mesh", mesh}});
    Scene s = loadScene(b.write(dir));
    EXPECT_EQ(s.triangleCount(), 2u);
    if (!firstHash) firstHash = hashScene(s);
    EXPECT_EQ(hashScene(s), firstHash) << "component type " << type;
  }
}

TEST(SceneLoad, NormalizedIntegerAttributes) {
  TempDir dir;
  GltfBuilder b;
  // UVs as normalized u8 (4-byte aligned stride) and normals as normalized i8 VEC3 (padded to 4).
  uint8_t uv8[4][4] = {{0, 0}, {255, 0}, {255, 255}, {0, 255}};
  int8_t n8[4][4] = {{0, 0, 127}, {0, 0, 127}, {0, 0, 127}, {0, 0, 127}};
  int uvView = b.addView(uv8, sizeof(uv8), 4);
  int nView = b.addView(n8, sizeof(n8), 4);
  json attributes = {{"POSITION", b.addVec3(quadPositions())},
                     {"TEXCOORD_0", b.addAccessor(uvView, kUByte, 4, "VEC2", true)},
                     {"NORMAL", b.addAccessor(nView, kByte, 4, "VEC3", true)}};
  int mesh = b.addMesh({{"attributes", attributes}, {"indices", b.addIndices(quadIndices(), kUShort)}});
  b.addNode({{"mesh", mesh}});
  Scene s = loadScene(b.write(dir));
  ASSERT_EQ(s.vertices.size(), 4u);
  EXPECT_EQ(s.vertices[2].uv, glm::vec2(1, 1));
  EXPECT_EQ(s.vertices[1].uv, glm::vec2(1, 0));
  for (const Vertex& v : s.vertices) expectNear(v.normal, {0, 0, 1});
}

TEST(SceneLoad, UnsignedShortUvs) {
  TempDir dir;
  GltfBuilder b;
  uint16_t uv16[4][2] = {{0, 0}, {65535, 0}, {65535, 32768}, {0, 65535}};
  int uv = b.addAccessor(b.addView(uv16, sizeof(uv16)), kUShort, 4, "VEC2", true);
  int mesh = b.addMesh({{"attributes", {{"POSITION", b.addVec3(quadPositions())}, {"TEXCOORD_0", uv}}},
                        {"indices", b.addIndices(quadIndices())}});
  b.addNode({{"mesh", mesh}});
  Scene s = loadScene(b.write(dir));
  bool found = false;
  for (const Vertex& v : s.vertices)
    if (std::abs(v.uv.y - 32768.0f / 65535.0f) < 1e-6f) found = v.uv.x == 1.0f;
  EXPECT_TRUE(found);
}

TEST(SceneLoad, NonIndexedTriangles) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  Scene s = loadScene(b.write(dir));
  EXPECT_EQ(s.triangleCount(), 2u);
  for (size_t t = 0; t < 2; ++t) expectNear(geometricNormal(s, t), {0, 0, 1});
}

TEST(SceneLoad, StripsAndFansBecomeTriangleLists) {
  for (int mode : {5, 6}) {
    TempDir dir;
    GltfBuilder b;
    // strip order for the unit quad: 0 1 3 2; fan order: 0 1 2 3
    std::vector<uint32_t> order = mode == 5 ? std::vector<uint32_t>{0, 1, 3, 2} : std::vector<uint32_t>{0, 1, 2, 3};
    b.addTriangles(quadPositions(), order, {{"mode", mode}});
    Scene s = loadScene(b.write(dir));
    ASSERT_EQ(s.triangleCount(), 2u) << "mode " << mode;
    for (size_t t = 0; t < 2; ++t) expectNear(geometricNormal(s, t), {0, 0, 1});
  }
}

TEST(SceneLoad, SparseAccessor) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  uint8_t sparseIndex[4] = {2};
  glm::vec3 value(3, 3, 0);
  int iv = b.addView(sparseIndex, 1);
  int vv = b.addView(&value, 12);
  b.doc["accessors"][0]["sparse"] = {{"count", 1},
                                     {"indices", {{"bufferView", iv}, {"componentType", kUByte}}},
                                     {"values", {{"bufferView", vv}}}};
  Scene s = loadScene(b.write(dir));
  EXPECT_TRUE(hasVertexAt(s, {3, 3, 0}));
  EXPECT_FALSE(hasVertexAt(s, {1, 1, 0}));
}

TEST(SceneLoad, DefaultSceneIsUsed) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());  // node 0 in scene 0
  int tri = b.addMesh({{"attributes", {{"POSITION", b.addVec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}})}}}});
  int node = b.addNode({{"mesh", tri}}, false);
  b.doc["scenes"].push_back({{"nodes", {node}}});
  b.doc["scene"] = 1;
  EXPECT_EQ(loadScene(b.write(dir)).triangleCount(), 1u);
  b.doc.erase("scene");  // then scene 0
  EXPECT_EQ(loadScene(b.write(dir)).triangleCount(), 2u);
}

TEST(SceneLoad, WithoutScenesEveryRootNodeIsShown) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.addNode({{"mesh", 0}, {"translation", {0, 0, 1}}});
  b.doc.erase("scenes");
  b.doc.erase("scene");
  fs::path p = b.write(dir);
  Scene s = loadScene(p);
  EXPECT_EQ(s.triangleCount(), 4u);
  EXPECT_TRUE(anyWarningHas(s.warnings, p.string(), "no scenes"));
}

TEST(SceneLoad, DefaultMaterialWhenNoneIsGiven) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["materials"] = {{{"name", "unused"}}};
  Scene s = loadScene(b.write(dir));
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[s.primitives[0].material].name, "default");
  EXPECT_EQ(s.materials[s.primitives[0].material].meanAlbedo, glm::vec3(1));
}

TEST(SceneLoad, CamerasPerspectiveAndOrthographic) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["cameras"] = {{{"type", "perspective"}, {"name", "main"},
                       {"perspective", {{"yfov", 0.5}, {"znear", 0.1}, {"zfar", 100}, {"aspectRatio", 1.5}}}},
                      {{"type", "orthographic"}, {"orthographic", {{"xmag", 1}, {"ymag", 1}, {"znear", 0.1}, {"zfar", 10}}}}};
  float h = std::sqrt(0.5f);
  b.addNode({{"camera", 0}, {"translation", {1, 2, 3}}, {"rotation", {0, h, 0, h}}});  // 90 deg about +Y
  b.addNode({{"camera", 1}});
  fs::path p = b.write(dir);
  Scene s = loadScene(p);
  ASSERT_EQ(s.cameras.size(), 1u);
  const Camera& c = s.cameras[0];
  EXPECT_EQ(c.name, "main");
  expectNear(c.position, {1, 2, 3});
  expectNear(c.forward, {-1, 0, 0});  // -Z turned 90 degrees about +Y
  expectNear(c.up, {0, 1, 0});
  EXPECT_FLOAT_EQ(c.yfov, 0.5f);
  EXPECT_FLOAT_EQ(c.aspect, 1.5f);
  EXPECT_FLOAT_EQ(c.znear, 0.1f);
  EXPECT_FLOAT_EQ(c.zfar, 100.0f);
  EXPECT_TRUE(anyWarningHas(s.warnings, p.string(), "cameras[1]", "orthographic"));
}

TEST(SceneLoad, PunctualLights) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  b.doc["extensionsRequired"] = {"KHR_lights_punctual"};
  b.doc["extensions"]["KHR_lights_punctual"]["lights"] = {
      {{"type", "point"}, {"color", {1, 0.5, 0.25}}, {"intensity", 20}, {"range", 7}},
      {{"type", "spot"}, {"spot", {{"innerConeAngle", 0.2}, {"outerConeAngle", 0.4}}}},
      {{"type", "directional"}, {"intensity", 3}}};
  b.addNode({{"translation", {0, 5, 0}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  float h = std::sqrt(0.5f);
  b.addNode({{"rotation", {-h, 0, 0, h}}, {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}});  // points down
  b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}});
  Scene s = loadScene(b.write(dir));
  ASSERT_EQ(s.lights.size(), 3u);
  EXPECT_EQ(s.lights[0].type, LightType::Point);
  expectNear(s.lights[0].position, {0, 5, 0});
  expectNear(s.lights[0].color, {1, 0.5f, 0.25f});
  EXPECT_FLOAT_EQ(s.lights[0].intensity, 20.0f);
  EXPECT_FLOAT_EQ(s.lights[0].range, 7.0f);
  EXPECT_EQ(s.lights[1].type, LightType::Spot);
  expectNear(s.lights[1].direction, {0, -1, 0});
  EXPECT_FLOAT_EQ(s.lights[1].innerConeAngle, 0.2f);
  EXPECT_FLOAT_EQ(s.lights[1].outerConeAngle, 0.4f);
  EXPECT_EQ(s.lights[2].type, LightType::Directional);
  expectNear(s.lights[2].direction, {0, 0, -1});
}

TEST(SceneLoad, EmissiveStrengthAndAlphaModes) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  b.doc["materials"] = {{{"emissiveFactor", {1, 0.5, 0}},
                         {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 40}}}}},
                         {"alphaMode", "MASK"}, {"alphaCutoff", 0.25}, {"doubleSided", true}},
                        {{"alphaMode", "BLEND"}}};
  Scene s = loadScene(b.write(dir));
  expectNear(s.materials[0].emissive, {40, 20, 0});
  EXPECT_EQ(s.materials[0].alphaMode, AlphaMode::Mask);
  EXPECT_FLOAT_EQ(s.materials[0].alphaCutoff, 0.25f);
  EXPECT_TRUE(s.materials[0].doubleSided);
  EXPECT_EQ(s.materials[1].alphaMode, AlphaMode::Blend);
}

float srgbToLinear(uint8_t c) {
  double v = c / 255.0;
  return float(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
}

// 2x2 RGBA: red, green, blue, white; the white texel is transparent.
std::vector<uint8_t> testPixels() { return {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 0}; }

void addTexturedMaterial(GltfBuilder& b, json image, const char* alphaMode) {
  b.doc["images"] = {image};
  b.doc["textures"] = {{{"source", 0}}};
  b.doc["materials"] = {{{"name", "tex"},
                         {"alphaMode", alphaMode},
                         {"pbrMetallicRoughness",
                          {{"baseColorFactor", {0.5, 1, 1, 1}}, {"baseColorTexture", {{"index", 0}}}}}}};
}

TEST(SceneLoad, TextureDecodedAndMeanAlbedo) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  std::vector<uint8_t> png = encodePng(2, 2, testPixels());
  writeBytes(dir.file("tex.png"), png.data(), png.size());
  addTexturedMaterial(b, {{"uri", "tex.png"}}, "OPAQUE");
  Scene s = loadScene(b.write(dir));
  ASSERT_EQ(s.textures.size(), 1u);
  const Texture& t = s.textures[0];
  EXPECT_EQ(t.name, "tex.png");
  EXPECT_EQ(t.width, 2u);
  EXPECT_EQ(t.height, 2u);
  EXPECT_EQ(t.rgba8, testPixels());
  EXPECT_EQ(s.materials[0].baseColorTexture, 0);
  // Opaque: every texel counts. Each channel: one texel at 255 plus the white one.
  float mean = 2 * srgbToLinear(255) / 4;
  expectNear(s.materials[0].meanAlbedo, {0.5f * mean, mean, mean}, 1e-6f);
}

TEST(SceneLoad, MaskedTextureMeanIsAlphaWeighted) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  std::vector<uint8_t> png = encodePng(2, 2, testPixels());
  addTexturedMaterial(b, {{"uri", "data:image/png;base64," + base64(png)}}, "MASK");
  Scene s = loadScene(b.write(dir));
  ASSERT_EQ(s.textures.size(), 1u);
  EXPECT_EQ(s.textures[0].name, "image[0]") << "data URIs are not names";
  float third = srgbToLinear(255) / 3;  // the transparent white texel does not count
  expectNear(s.materials[0].meanAlbedo, {0.5f * third, third, third}, 1e-6f);
}

TEST(SceneLoad, GlbWithEmbeddedImage) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  std::vector<uint8_t> png = encodePng(2, 2, testPixels());
  int view = b.addView(png.data(), png.size());
  addTexturedMaterial(b, {{"bufferView", view}, {"mimeType", "image/png"}}, "OPAQUE");
  Scene s = loadScene(b.writeGlb(dir));
  ASSERT_EQ(s.textures.size(), 1u);
  EXPECT_EQ(s.textures[0].name, "image[0]");
  EXPECT_EQ(s.textures[0].rgba8, testPixels());
  EXPECT_EQ(s.triangleCount(), 2u);
}

TEST(SceneLoad, TextureTransformIsIgnoredWithWarning) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  std::vector<uint8_t> png = encodePng(2, 2, testPixels());
  addTexturedMaterial(b, {{"uri", "data:image/png;base64," + base64(png)}}, "OPAQUE");
  b.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
      {"KHR_texture_transform", {{"scale", {2, 2}}}}};
  fs::path p = b.write(dir);
  Scene s = loadScene(p);
  EXPECT_TRUE(anyWarningHas(s.warnings, p.string(), "materials[0]", "KHR_texture_transform"));
}

TEST(SceneLoad, GltfGlbAndExternalBufferGiveTheSameScene) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  uint64_t embedded = hashScene(loadScene(b.write(dir)));
  EXPECT_EQ(hashScene(loadScene(b.writeGlb(dir))), embedded);
  EXPECT_EQ(hashScene(loadScene(b.writeExternal(dir, "external.gltf"))), embedded);
}

TEST(SceneLoad, HashFollowsContent) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  b.doc["materials"] = {{{"name", "a"}}};
  Scene s = loadScene(b.write(dir));
  uint64_t h = hashScene(s);
  Scene renamed = s;
  renamed.materials[0].name = "b";
  EXPECT_EQ(hashScene(renamed), h) << "names do not change lighting";
  Scene moved = s;
  moved.vertices[1].position.x += 1e-3f;
  EXPECT_NE(hashScene(moved), h);
  Scene recoloured = s;
  recoloured.materials[0].meanAlbedo.g = 0.5f;
  EXPECT_NE(hashScene(recoloured), h);
  Scene lit = s;
  lit.lights.push_back(Light{});
  EXPECT_NE(hashScene(lit), h);
}

TEST(SceneLoad, ZeroLengthNormalsAreRepaired) {
  TempDir dir;
  GltfBuilder b;
  std::vector<glm::vec3> normals(4, glm::vec3(0, 0, 1));
  normals[2] = glm::vec3(0);
  int n = b.addVec3(normals);
  b.addTriangles(quadPositions(), quadIndices(), {{"attributes", {{"POSITION", 1}, {"NORMAL", n}}}});
  fs::path p = b.write(dir);
  Scene s = loadScene(p);
  for (const Vertex& v : s.vertices) expectNear(v.normal, {0, 0, 1});
  EXPECT_TRUE(anyWarningHas(s.warnings, p.string(), "1 zero-length normals"));
}

TEST(SceneLoad, AreaLightFromPrimitiveExtrasUnderATransform) {
  TempDir dir;
  GltfBuilder b;
  int mesh = b.addMesh({{"attributes", {{"POSITION", b.addVec3(quadPositions())}}},
                        {"indices", b.addIndices(quadIndices())},
                        {"material", 0},
                        {"extras", {{"bounce_area_light", true}}}},
                       "panel");
  float h = std::sqrt(0.5f);
  b.addNode({{"mesh", mesh}, {"translation", {0, 3, 0}}, {"rotation", {h, 0, 0, h}}, {"scale", {2, 4, 1}}});
  b.doc["materials"] = {{{"emissiveFactor", {1, 0.5, 0.5}},
                         {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 10}}}}}}};
  Scene s = loadScene(b.write(dir));
  ASSERT_EQ(s.lights.size(), 1u);
  const Light& l = s.lights[0];
  EXPECT_EQ(l.type, LightType::Area);
  EXPECT_EQ(l.name, "panel/0");
  // The quad (0..1)^2 in XY, scaled to 2 x 4, turned +90 deg about X (y -> z), raised by 3.
  expectNear(l.position, {1, 3, 2});
  expectNear(l.direction, {0, -1, 0});  // +Z turned about X points to -Y
  EXPECT_NEAR(l.area(), 8.0f, 1e-5f);
  expectNear(l.color * l.intensity, {10, 5, 5});
  EXPECT_EQ(s.triangleCount(), 2u) << "the quad stays in the triangle list";
}

}  // namespace
