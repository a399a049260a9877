// Bounded, deterministic fuzzing of loadScene: mutants of the Cornell Box and of a small
// textured glTF (byte flips, truncations, numeric field changes, deleted keys, extra child
// links, as .gltf and .glb) must either load into a consistent scene (finite data, indices
// in range) or throw bounce::Error. A crash or any other exception fails the test.
#include "engine/error.h"
#include "engine/scene/scene.h"
#include "tests/unit/scene_fixture.h"

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <iostream>
#include <sstream>

using namespace scene_test;
using namespace bounce::scene;

namespace {

// Deterministic by default; BOUNCE_FUZZ_SEED / BOUNCE_FUZZ_COUNT allow longer local runs.
uint32_t fuzzSeed() { return std::getenv("BOUNCE_FUZZ_SEED") ? uint32_t(std::stoul(std::getenv("BOUNCE_FUZZ_SEED"))) : 20240611u; }
int mutantsPerInput() { return std::getenv("BOUNCE_FUZZ_COUNT") ? std::stoi(std::getenv("BOUNCE_FUZZ_COUNT")) : 600; }

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Everything a consumer of a loaded scene relies on.
void expectConsistent(const Scene& s, const std::string& what) {
  ASSERT_EQ(s.indices.size() % 3, 0u) << what;
  ASSERT_FALSE(s.indices.empty()) << what;
  for (uint32_t i : s.indices) ASSERT_LT(i, s.vertices.size()) << what;
  for (const Vertex& v : s.vertices) {
    ASSERT_TRUE(finite(v.position) && finite(v.normal)) << what;
    ASSERT_TRUE(std::isfinite(v.uv.x) && std::isfinite(v.uv.y)) << what;
    ASSERT_NEAR(glm::length(v.normal), 1.0f, 1e-3f) << what;
  }
  for (const Primitive& p : s.primitives) {
    ASSERT_LE(uint64_t(p.firstIndex) + p.indexCount, s.indices.size()) << what;
    ASSERT_LT(p.material, s.materials.size()) << what;
  }
  for (const Material& m : s.materials) {
    ASSERT_TRUE(m.baseColorTexture >= -1 && m.baseColorTexture < int(s.textures.size())) << what;
    ASSERT_TRUE(finite(m.emissive) && finite(m.meanAlbedo)) << what;
  }
  for (const Texture& t : s.textures) ASSERT_EQ(t.rgba8.size(), size_t(t.width) * t.height * 4) << what;
  for (const Light& l : s.lights) ASSERT_TRUE(finite(l.position) && finite(l.direction) && finite(l.color)) << what;
  for (const Camera& c : s.cameras) ASSERT_TRUE(finite(c.position) && finite(c.forward) && finite(c.up)) << what;
}

// A small glTF with most features: hierarchy, normals, normalized UVs, u16 indices, sparse
// positions, an embedded PNG, a camera and a punctual light.
GltfBuilder texturedScene() {
  GltfBuilder b;
  std::vector<glm::vec3> normals(4, glm::vec3(0, 0, 1));
  uint16_t uv16[4][2] = {{0, 0}, {65535, 0}, {65535, 65535}, {0, 65535}};
  json attributes = {{"POSITION", b.addVec3(quadPositions())},
                     {"NORMAL", b.addVec3(normals)},
                     {"TEXCOORD_0", b.addAccessor(b.addView(uv16, sizeof(uv16)), kUShort, 4, "VEC2", true)}};
  uint8_t sparseIndex[4] = {3};
  glm::vec3 sparseValue(0, 2, 0);
  int iv = b.addView(sparseIndex, 1), vv = b.addView(&sparseValue, 12);
  b.doc["accessors"][0]["sparse"] = {{"count", 1},
                                     {"indices", {{"bufferView", iv}, {"componentType", kUByte}}},
                                     {"values", {{"bufferView", vv}}}};
  int mesh = b.addMesh({{"attributes", attributes}, {"indices", b.addIndices(quadIndices(), kUShort)}, {"material", 0}});
  std::vector<uint8_t> pixels;
  for (int i = 0; i < 16; ++i) pixels.insert(pixels.end(), {uint8_t(i * 16), uint8_t(255 - i * 16), 128, 255});
  b.doc["images"] = {{{"uri", "data:image/png;base64," + base64(encodePng(4, 4, pixels))}}};
  b.doc["textures"] = {{{"source", 0}}};
  b.doc["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}, {"emissiveFactor", {0, 0, 0}}}};
  b.doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.7}, {"znear", 0.1}}}}};
  b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  b.doc["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "spot"}, {"spot", json::object()}}};
  int child = b.addNode({{"mesh", mesh}, {"scale", {1, 2, 1}}}, false);
  int cam = b.addNode({{"camera", 0}, {"translation", {0, 0, 4}}}, false);
  int light = b.addNode({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}}, false);
  b.addNode({{"translation", {1, 0, 0}}, {"children", {child, cam, light}}});
  return b;
}

// Pointers to every number (or every object key) in a JSON document.
void collect(json& j, const json::json_pointer& at, std::vector<json::json_pointer>& numbers,
             std::vector<json::json_pointer>& keys) {
  if (j.is_number()) numbers.push_back(at);
  if (j.is_object())
    for (auto& [k, v] : j.items()) {
      keys.push_back(at / k);
      collect(v, at / k, numbers, keys);
    }
  if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i) collect(j[i], at / i, numbers, keys);
}

std::string mutateJson(const std::string& text, std::mt19937& rng) {
  json doc = json::parse(text);
  std::vector<json::json_pointer> numbers, keys;
  collect(doc, json::json_pointer(), numbers, keys);
  auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  switch (pick(3)) {
    case 0: {  // a numeric field gets a hostile value
      const double values[] = {-1, 0, 1, 2, 3, 7, 255, 65535, 4294967295.0, 4294967296.0, -2147483648.0,
                               2147483647.0, 1e300, -1e300, 0.5, 5120, 5121, 5123, 5125, 5126, 1e-30};
      double v = values[pick(std::size(values))];
      doc[numbers[pick(numbers.size())]] = std::floor(v) == v && std::abs(v) < 9e18 ? json(int64_t(v)) : json(v);
      break;
    }
    case 1: {  // a key disappears
      json::json_pointer p = keys[pick(keys.size())];
      std::string key = p.back();
      p.pop_back();
      doc[p].erase(key);
      break;
    }
    default: {  // a node gains a child (cycles, second parents, bad indices)
      if (!doc.contains("nodes") || doc["nodes"].empty()) return doc.dump();
      size_t n = doc["nodes"].size();
      doc["nodes"][pick(n)]["children"].push_back(int(pick(n + 2)));
      break;
    }
  }
  return doc.dump();
}

std::string mutateBytes(std::string bytes, std::mt19937& rng) {
  auto pick = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  if (pick(2) == 0) {  // truncate
    bytes.resize(pick(bytes.size()));
  } else {  // flip 1..8 bytes
    for (size_t k = 0, n = 1 + pick(8); k < n; ++k) bytes[pick(bytes.size())] ^= char(1 + pick(255));
  }
  return bytes;
}

struct FuzzCounts {
  int loaded = 0, rejected = 0;
};

void loadMutant(const fs::path& p, const std::string& what, FuzzCounts& counts) {
  try {
    Scene s = loadScene(p);
    ++counts.loaded;
    expectConsistent(s, what);
  } catch (const bounce::Error& e) {
    ++counts.rejected;
    if (std::getenv("BOUNCE_FUZZ_VERBOSE")) std::cout << what << ": " << e.what() << "\n";
    ASSERT_NE(std::string(e.what()).find(p.string()), std::string::npos) << what << ": " << e.what();
  } catch (const std::exception& e) {
    FAIL() << what << ": not a bounce::Error: " << e.what();
  }
}

void fuzz(const std::string& name, const std::string& gltfText, const std::string& glbBytes) {
  TempDir dir;
  std::mt19937 rng(fuzzSeed());
  FuzzCounts counts;
  std::ostringstream quiet;  // warnings of hundreds of broken files are not of interest
  std::streambuf* saved = std::cerr.rdbuf(quiet.rdbuf());
  auto start = std::chrono::steady_clock::now();
  for (int i = 0, n = mutantsPerInput(); i < n && !::testing::Test::HasFatalFailure(); ++i) {
    std::string what = name + " mutant " + std::to_string(i);
    int kind = i % 3;
    std::string bytes = kind == 0 ? mutateJson(gltfText, rng) : kind == 1 ? mutateBytes(gltfText, rng) : mutateBytes(glbBytes, rng);
    fs::path p = dir.file(kind == 2 ? "mutant.glb" : "mutant.gltf");
    writeText(p, bytes);
    loadMutant(p, what, counts);
  }
  std::cerr.rdbuf(saved);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << name << ": " << counts.loaded << " mutants loaded, " << counts.rejected << " rejected in " << seconds
            << " s\n";
  EXPECT_GT(counts.rejected, 0) << "mutations should break some files";
  EXPECT_GT(counts.loaded, 0) << "mutations should leave some files loadable";
}

std::string readText(const fs::path& p) {
  std::vector<uint8_t> b = readBytes(p);
  return std::string(b.begin(), b.end());
}

TEST(SceneFuzz, CornellBoxMutants) {
  TempDir dir;
  std::string text = readText(builtinCornellBoxPath());
  // The same scene as GLB: the buffer moves into the BIN chunk.
  GltfBuilder glb;
  json doc = json::parse(text);
  std::string uri = doc["buffers"][0]["uri"];
  std::string payload = uri.substr(uri.find(',') + 1);
  // base64 decode (test-only, tiny)
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  int acc = 0, bits = 0;
  for (char c : payload) {
    int v = value(c);
    if (v < 0) continue;
    acc = (acc << 6) | v, bits += 6;
    if (bits >= 8) glb.bin.push_back(uint8_t((acc >> (bits - 8)) & 0xff)), bits -= 8;
  }
  doc.erase("buffers");
  glb.doc = doc;
  std::string glbBytes = readText(glb.writeGlb(dir));
  ASSERT_EQ(loadScene(dir.file("scene.glb")).triangleCount(), 32u) << "the GLB form loads";
  fuzz("cornell", text, glbBytes);
}

TEST(SceneFuzz, TexturedSceneMutants) {
  TempDir dir;
  GltfBuilder b = texturedScene();
  Scene clean = loadScene(b.write(dir));
  ASSERT_EQ(clean.triangleCount(), 2u);
  ASSERT_EQ(clean.textures.size(), 1u);
  ASSERT_EQ(clean.lights.size(), 1u);
  ASSERT_EQ(clean.cameras.size(), 1u);
  fuzz("textured", b.text(), readText(b.writeGlb(dir)));
}

}  // namespace
