// Bad glTF input: every case must end in bounce::Error (or a warning) whose message names the
// file and the element at fault — never a crash.
#include "engine/error.h"
#include "engine/scene/scene.h"
#include "tests/unit/scene_fixture.h"

#include <cmath>
#include <limits>

using namespace scene_test;
using bounce::scene::loadScene;
using bounce::scene::Scene;

namespace {

// Loads `path` expecting an error that names the file and contains every fragment.
void expectError(const fs::path& path, std::initializer_list<const char*> fragments) {
  std::string message = errorOf([&] { loadScene(path); });
  EXPECT_TRUE(contains(message, path.string()));
  for (const char* f : fragments) EXPECT_TRUE(contains(message, f));
}

TEST(SceneLoadErrors, MissingFile) {
  TempDir dir;
  expectError(dir.file("nowhere.gltf"), {"file not found"});
}

TEST(SceneLoadErrors, MalformedJson) {
  TempDir dir;
  fs::path p = dir.file("broken.gltf");
  writeText(p, R"({"asset": {"version": "2.0"}, "nodes": [ {"mesh": 0, } )");
  expectError(p, {"invalid glTF", "parse error"});
}

TEST(SceneLoadErrors, EmptyFile) {
  TempDir dir;
  fs::path p = dir.file("empty.gltf");
  writeText(p, "");
  expectError(p, {"empty"});
}

TEST(SceneLoadErrors, ExternalBufferShorterThanDeclared) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  fs::path p = b.writeExternal(dir);
  std::vector<uint8_t> bin = readBytes(dir.file("buffer.bin"));
  bin.resize(bin.size() / 2);
  writeBytes(dir.file("buffer.bin"), bin.data(), bin.size());
  expectError(p, {"buffer.bin"});
}

TEST(SceneLoadErrors, GlbTruncated) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  fs::path p = b.writeGlb(dir);
  std::vector<uint8_t> bytes = readBytes(p);
  bytes.resize(bytes.size() - 16);
  writeBytes(p, bytes.data(), bytes.size());
  expectError(p, {"GLB header", "exceeds file size"});
}

TEST(SceneLoadErrors, AccessorRunsPastBufferView) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["accessors"][0]["count"] = 5;  // 4 positions stored
  expectError(b.write(dir), {"meshes[0].primitives[0].attributes.POSITION (accessor 0)", "bufferViews[0]",
                             "run past the end"});
}

TEST(SceneLoadErrors, AccessorOffsetPastBufferView) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["accessors"][1]["byteOffset"] = 1u << 31;
  expectError(b.write(dir), {"meshes[0].primitives[0].indices (accessor 1)", "run past the end"});
}

TEST(SceneLoadErrors, BufferViewRunsPastBuffer) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["bufferViews"][0]["byteOffset"] = 40;
  expectError(b.write(dir), {"attributes.POSITION (accessor 0)", "bufferViews[0] (byteOffset 40",
                             "runs past the end of buffers[0]"});
}

TEST(SceneLoadErrors, StrideSmallerThanElement) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["bufferViews"][0]["byteStride"] = 8;
  expectError(b.write(dir), {"attributes.POSITION (accessor 0)", "byteStride 8"});
}

TEST(SceneLoadErrors, IndexOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), {0, 1, 2, 0, 2, 4});
  expectError(b.write(dir), {"meshes[0].primitives[0].indices (accessor 1)", "index 4 at position 5",
                             "out of range (4 vertices)"});
}

TEST(SceneLoadErrors, MissingAccessor) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 7;
  expectError(b.write(dir), {"meshes[0].primitives[0].attributes.NORMAL", "accessor 7 does not exist"});
}

TEST(SceneLoadErrors, MissingPosition) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["meshes"][0]["primitives"][0]["attributes"] = {{"TEXCOORD_0", 0}};
  expectError(b.write(dir), {"meshes[0].primitives[0].attributes", "POSITION is missing"});
}

TEST(SceneLoadErrors, WrongAttributeType) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["accessors"][0]["type"] = "VEC2";
  b.doc["accessors"][0]["count"] = 6;
  expectError(b.write(dir), {"attributes.POSITION (accessor 0)", "type VEC2, expected VEC3"});
}

TEST(SceneLoadErrors, NodeCycle) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());  // node 0, a root
  b.addNode({{"children", {2}}}, false);           // node 1 -> 2 -> 1
  b.addNode({{"children", {1}}}, false);
  expectError(b.write(dir), {"node cycle", "nodes[1]", "nodes[2]"});
}

TEST(SceneLoadErrors, NodeIsItsOwnChild) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["nodes"][0]["children"] = {0};
  expectError(b.write(dir), {"nodes[0].children[0]", "node cycle"});
}

TEST(SceneLoadErrors, NodeWithTwoParents) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());  // node 0
  b.doc["nodes"][0].erase("mesh");
  int child = b.addNode({{"mesh", 0}}, false);    // node 1
  b.doc["nodes"][0]["children"] = {child};
  b.addNode({{"children", {child}}});              // node 2, also a parent of node 1
  expectError(b.write(dir), {"nodes[2].children[0]", "nodes[1] already has parent nodes[0]"});
}

TEST(SceneLoadErrors, ChildIndexOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["nodes"][0]["children"] = {12};
  expectError(b.write(dir), {"nodes[0].children[0]", "node 12 does not exist"});
}

TEST(SceneLoadErrors, SceneRootOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["scenes"][0]["nodes"].push_back(5);
  expectError(b.write(dir), {"scenes[0].nodes[1]", "node 5 does not exist"});
}

TEST(SceneLoadErrors, UnknownRequiredExtension) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["extensionsUsed"] = {"KHR_lights_punctual", "KHR_draco_mesh_compression"};
  b.doc["extensionsRequired"] = {"KHR_lights_punctual", "KHR_draco_mesh_compression"};
  expectError(b.write(dir), {"extensionsRequired[1]", "KHR_draco_mesh_compression", "not supported"});
}

TEST(SceneLoadErrors, UnknownOptionalExtensionIsFine) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["extensionsUsed"] = {"EXT_something_new"};
  EXPECT_EQ(loadScene(b.write(dir)).triangleCount(), 2u);
}

TEST(SceneLoadErrors, DeepNestingDoesNotCrash) {
  TempDir dir;
  std::string deep = std::string(R"({"asset": {"version": "2.0"}, "extras": )") +
                     std::string(100000, '[') + std::string(100000, ']') + "}";
  fs::path p = dir.file("deep.gltf");
  writeText(p, deep);
  expectError(p, {"JSON", "nesting deeper than 64"});
  writeText(p, std::string(100000, '{'));  // unbalanced
  expectError(p, {"JSON", "nesting deeper than 64"});
}

TEST(SceneLoadErrors, NestingLimitIsExact) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["extras"] = nestedArrays(63);  // 64 levels with the root object
  EXPECT_EQ(loadScene(b.write(dir)).triangleCount(), 2u);
  b.doc["extras"] = nestedArrays(64);
  expectError(b.write(dir), {"nesting deeper than 64"});
  expectError(b.writeGlb(dir), {"nesting deeper than 64"});  // the GLB JSON chunk is scanned too
}

TEST(SceneLoadErrors, BracketsInsideStringsDoNotCount) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["extras"] = {{"text", std::string(1000, '[') + "\\\"" + std::string(1000, '{')}};
  EXPECT_EQ(loadScene(b.write(dir)).triangleCount(), 2u);
}

TEST(SceneLoadErrors, LinePrimitiveIsSkippedWithWarning) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  json lines = {{"attributes", {{"POSITION", 0}}}, {"mode", 1}};
  b.doc["meshes"][0]["primitives"].push_back(lines);
  fs::path p = b.write(dir);
  auto scene = loadScene(p);
  EXPECT_EQ(scene.triangleCount(), 2u);
  EXPECT_EQ(scene.primitives.size(), 1u);
  EXPECT_TRUE(anyWarningHas(scene.warnings, p.string(), "meshes[0].primitives[1]", "LINES"));
}

TEST(SceneLoadErrors, UnknownPrimitiveMode) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"mode", 9}});
  expectError(b.write(dir), {"meshes[0].primitives[0].mode", "unknown primitive mode 9"});
}

TEST(SceneLoadErrors, ZeroAreaTrianglesAreDropped) {
  TempDir dir;
  GltfBuilder b;
  // A good quad, a triangle with a repeated index, and three collinear points.
  std::vector<glm::vec3> pos = quadPositions();
  pos.push_back({2, 0, 0});
  pos.push_back({3, 0, 0});
  b.addTriangles(pos, {0, 1, 2, 0, 2, 3, 1, 1, 2, 1, 4, 5});
  fs::path p = b.write(dir);
  auto scene = loadScene(p);
  EXPECT_EQ(scene.triangleCount(), 2u);
  EXPECT_EQ(scene.droppedDegenerateTriangles, 2u);
  EXPECT_TRUE(anyWarningHas(scene.warnings, p.string(), "2 zero-area triangles dropped"));
  for (const auto& v : scene.vertices) EXPECT_TRUE(std::isfinite(glm::length(v.normal)));
}

TEST(SceneLoadErrors, OnlyDegenerateTrianglesIsAnError) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}});
  expectError(b.write(dir), {"no triangles"});
}

TEST(SceneLoadErrors, NaNPosition) {
  TempDir dir;
  GltfBuilder b;
  std::vector<glm::vec3> pos = quadPositions();
  pos[2].y = std::numeric_limits<float>::quiet_NaN();
  b.addTriangles(pos, quadIndices());
  expectError(b.write(dir), {"meshes[0].primitives[0].attributes.POSITION (accessor 0)", "element 2",
                             "not finite"});
}

TEST(SceneLoadErrors, InfiniteNormal) {
  TempDir dir;
  GltfBuilder b;
  std::vector<glm::vec3> normals(4, glm::vec3(0, 0, 1));
  normals[1].x = std::numeric_limits<float>::infinity();
  int normal = b.addVec3(normals);
  b.addTriangles(quadPositions(), quadIndices(), {{"attributes", {{"POSITION", 1}, {"NORMAL", normal}}}});
  // addTriangles added POSITION as accessor 1 after the normals (accessor 0)
  expectError(b.write(dir), {"attributes.NORMAL (accessor 0)", "element 1", "not finite"});
}

TEST(SceneLoadErrors, MissingTextureFallsBackToFactor) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  b.doc["images"] = {{{"uri", "missing.png"}}};
  b.doc["textures"] = {{{"source", 0}}};
  b.doc["materials"] = {{{"name", "brick"},
                         {"pbrMetallicRoughness",
                          {{"baseColorFactor", {0.5, 0.25, 1.0, 1.0}}, {"baseColorTexture", {{"index", 0}}}}}}};
  fs::path p = b.write(dir);
  auto scene = loadScene(p);
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_EQ(scene.materials[0].baseColorTexture, -1);
  EXPECT_TRUE(scene.textures.empty());
  EXPECT_NEAR(scene.materials[0].meanAlbedo.r, 0.5f, 1e-6f);
  EXPECT_NEAR(scene.materials[0].meanAlbedo.g, 0.25f, 1e-6f);
  EXPECT_TRUE(anyWarningHas(scene.warnings, p.string(), "materials[0] 'brick'", "missing.png"));
}

TEST(SceneLoadErrors, UndecodableTextureFallsBackToFactor) {
  TempDir dir;
  writeText(dir.file("garbage.png"), "this is not a PNG file at all");
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  b.doc["images"] = {{{"uri", "garbage.png"}}};
  b.doc["textures"] = {{{"source", 0}}};
  b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  fs::path p = b.write(dir);
  auto scene = loadScene(p);
  EXPECT_EQ(scene.materials[0].baseColorTexture, -1);
  EXPECT_TRUE(anyWarningHas(scene.warnings, p.string(), "materials[0]", "garbage.png"));
}

TEST(SceneLoadErrors, EmbeddedImageBufferViewOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  int view = b.addView("xxxx", 4);
  b.doc["bufferViews"][view]["byteOffset"] = 1 << 30;  // far past the buffer
  b.doc["images"] = {{{"bufferView", view}, {"mimeType", "image/png"}}};
  b.doc["textures"] = {{{"source", 0}}};
  b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  expectError(b.write(dir), {"images[0]", "bufferViews[2]", "runs past the end of buffers[0]"});
}

TEST(SceneLoadErrors, TextureIndexOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 3}}}}}}};
  expectError(b.write(dir), {"materials[0].pbrMetallicRoughness.baseColorTexture", "texture 3 does not exist"});
}

TEST(SceneLoadErrors, MaterialIndexOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 2}});
  expectError(b.write(dir), {"meshes[0].primitives[0].material", "material 2 does not exist"});
}

TEST(SceneLoadErrors, BadBaseColorFactor) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorFactor", {0.5, 0.5}}}}}};
  // tinygltf keeps the default factor and says so; bounce passes that on as a warning.
  fs::path p = b.write(dir);
  auto scene = loadScene(p);
  EXPECT_EQ(scene.materials[0].baseColorFactor, glm::vec4(1));
  EXPECT_TRUE(anyWarningHas(scene.warnings, p.string(), "baseColorFactor", "must be 4"));
  b.doc["materials"] = {{{"emissiveFactor", {0.5, 0.5}}}};
  expectError(b.write(dir), {"emissiveFactor", "3"});
}

TEST(SceneLoadErrors, BadNodeTransform) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["nodes"][0]["matrix"] = {1, 0, 0, 0, 1};
  expectError(b.write(dir), {"nodes[0].matrix", "expected 16"});
}

TEST(SceneLoadErrors, MeshIndexOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["nodes"][0]["mesh"] = 4;
  expectError(b.write(dir), {"nodes[0].mesh", "mesh 4 does not exist"});
}

TEST(SceneLoadErrors, DefaultSceneOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["scene"] = 3;
  expectError(b.write(dir), {"scene", "scene 3 does not exist"});
}

TEST(SceneLoadErrors, SparseIndexOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  uint16_t sparseIndex = 9;
  glm::vec3 value(5, 5, 5);
  int iv = b.addView(&sparseIndex, 2);
  int vv = b.addView(&value, 12);
  b.doc["accessors"][0]["sparse"] = {{"count", 1},
                                     {"indices", {{"bufferView", iv}, {"componentType", kUShort}}},
                                     {"values", {{"bufferView", vv}}}};
  expectError(b.write(dir), {"attributes.POSITION (accessor 0)", "sparse.indices[0] = 9", "out of range"});
}

TEST(SceneLoadErrors, AreaLightThatIsNotAQuad) {
  TempDir dir;
  GltfBuilder b;
  std::vector<glm::vec3> pos = quadPositions();
  pos[2] = {1.5f, 1, 0};  // a trapezoid
  b.addTriangles(pos, quadIndices(), {{"material", 0}});
  b.doc["nodes"][0]["extras"] = {{"bounce_area_light", true}};
  b.doc["materials"] = {{{"emissiveFactor", {1, 1, 1}}}};
  expectError(b.write(dir), {"meshes[0].primitives[0]", "bounce_area_light", "parallelogram"});
}

TEST(SceneLoadErrors, AreaLightWithoutEmission) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"extras", {{"bounce_area_light", true}}}});
  expectError(b.write(dir), {"meshes[0].primitives[0]", "not emissive"});
}

TEST(SceneLoadErrors, BadSpotCone) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  b.doc["extensions"]["KHR_lights_punctual"]["lights"] = {
      {{"type", "spot"}, {"spot", {{"innerConeAngle", 0.8}, {"outerConeAngle", 0.5}}}}};
  b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  expectError(b.write(dir), {"extensions.KHR_lights_punctual.lights[0].spot", "cone angles"});
}

TEST(SceneLoadErrors, LightIndexOutOfRange) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices());
  b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}});
  expectError(b.write(dir), {"nodes[1].extensions.KHR_lights_punctual.light", "light 2 does not exist"});
}

}  // namespace

namespace {

TEST(SceneLoadErrors, DirectoryAsBufferOrImage) {
  TempDir dir;
  fs::create_directories(dir.file("sub"));
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  json doc = b.finished(false, "sub");  // the buffer's uri names a directory
  fs::path p = dir.file("dirbuffer.gltf");
  writeText(p, doc.dump());
  expectError(p, {"invalid glTF", "sub"});

  b.doc["images"] = {{{"uri", "sub"}}};
  b.doc["textures"] = {{{"source", 0}}};
  b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  fs::path q = b.write(dir);
  Scene s = loadScene(q);
  EXPECT_EQ(s.materials[0].baseColorTexture, -1);
  EXPECT_TRUE(anyWarningHas(s.warnings, q.string(), "materials[0]", "'sub'"));
}

}  // namespace

namespace {

// Found by the fuzz test: doubles that are finite but overflow a float.
TEST(SceneLoadErrors, NumbersThatOverflowAFloat) {
  TempDir dir;
  GltfBuilder b;
  b.addTriangles(quadPositions(), quadIndices(), {{"material", 0}});
  b.doc["materials"] = {{{"emissiveFactor", {1, 1, 1}},
                         {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 1e300}}}}}}};
  expectError(b.write(dir), {"materials[0].extensions.KHR_materials_emissive_strength.emissiveStrength"});
  b.doc["materials"] = {{{"emissiveFactor", {1, 1, 1}},
                         {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 3e38}}}}}},
                        {{"emissiveFactor", {1, 1, 1e300}}}};
  expectError(b.write(dir), {"materials[0].extensions.KHR_materials_emissive_strength", "overflows"});
  b.doc["materials"].erase(0);
  expectError(b.write(dir), {"materials[0].emissiveFactor", "finite"});
  b.doc.erase("materials");
  b.doc["meshes"][0]["primitives"][0].erase("material");
  b.doc["nodes"][0]["translation"] = {1e300, 0, 0};
  expectError(b.write(dir), {"nodes[0].translation", "finite"});
  b.doc["nodes"][0]["translation"] = {3e38, 0, 0};
  b.doc["nodes"][0]["scale"] = {3e38, 1, 1};
  b.addNode({{"children", {0}}, {"scale", {10, 10, 10}}});
  b.doc["scenes"][0]["nodes"] = {1};
  expectError(b.write(dir), {"nodes[0]", "overflows a float"});
}

}  // namespace
