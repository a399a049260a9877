// Crytek Sponza (shared/content/sponza, see its README.md): the whole file loads, with the
// published triangle count, materials, textures, bounds and per-material mean albedo.
#include "engine/scene/scene.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

using namespace bounce::scene;

namespace {

const std::filesystem::path kSponza = BOUNCE_SHARED_DIR "/content/sponza/Sponza.gltf";

struct Loaded {
  Scene scene;
  double seconds = 0;
};

const Loaded& sponza() {
  static const Loaded loaded = [] {
    auto start = std::chrono::steady_clock::now();
    Loaded l{loadScene(kSponza)};
    l.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "Sponza: loaded in " << l.seconds << " s: " << l.scene.triangleCount() << " triangles ("
              << l.scene.droppedDegenerateTriangles << " zero-area dropped), " << l.scene.vertices.size()
              << " vertices, " << l.scene.textures.size() << " textures\n";
    return l;
  }();
  return loaded;
}

class Sponza : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kSponza)) GTEST_SKIP() << "Sponza not found at " << kSponza;
  }
};

TEST_F(Sponza, TrianglesMaterialsTextures) {
  const Scene& s = sponza().scene;
  EXPECT_EQ(s.triangleCount() + s.droppedDegenerateTriangles, 262249u);
  EXPECT_LT(s.droppedDegenerateTriangles, 100u);
  EXPECT_EQ(s.primitives.size(), 24u);
  EXPECT_EQ(s.materials.size(), 24u);
  EXPECT_EQ(s.textures.size(), 24u);
  for (const Material& m : s.materials) EXPECT_GE(m.baseColorTexture, 0) << m.name;
  for (const Texture& t : s.textures) {
    EXPECT_GT(t.width, 0u);
    EXPECT_EQ(t.rgba8.size(), size_t(t.width) * t.height * 4) << t.name;
  }
  for (const std::string& w : s.warnings)
    EXPECT_NE(w.find("zero-area"), std::string::npos) << "unexpected warning: " << w;
  RecordProperty("load_seconds", std::to_string(sponza().seconds));
  RecordProperty("zero_area_dropped", std::to_string(s.droppedDegenerateTriangles));
}

// The bounding box Sponza's own README (../shared/content/sponza/README.md) states.
TEST_F(Sponza, BoundsMatchTheReadme) {
  const Bounds& b = sponza().scene.bounds;
  const glm::vec3 min(-1920.946f, -126.442f, -1182.807f), max(1799.908f, 1429.433f, 1105.426f);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(b.min[k], min[k], 2e-3f) << "axis " << k;
    EXPECT_NEAR(b.max[k], max[k], 2e-3f) << "axis " << k;
  }
}

TEST_F(Sponza, MeanAlbedoMatchesTheFilesExtras) {
  std::ifstream in(kSponza);
  nlohmann::json doc = nlohmann::json::parse(in);
  const Scene& s = sponza().scene;
  ASSERT_EQ(doc["materials"].size(), s.materials.size());
  double worst = 0;
  for (size_t i = 0; i < s.materials.size(); ++i) {
    const auto& expected = doc["materials"][i]["extras"]["meanBaseColorLinear"];
    for (int c = 0; c < 3; ++c) {
      double diff = std::abs(double(s.materials[i].meanAlbedo[c]) - expected[size_t(c)].get<double>());
      worst = std::max(worst, diff);
      EXPECT_LT(diff, 2e-3) << s.materials[i].name << " channel " << c;  // extras are rounded to 1e-4
    }
  }
  std::cout << "Sponza: worst mean-albedo difference from extras " << worst << "\n";
}

TEST_F(Sponza, NormalsAreUnitAndIndicesInRange) {
  const Scene& s = sponza().scene;
  for (const Vertex& v : s.vertices) ASSERT_NEAR(glm::length(v.normal), 1.0f, 1e-4f);
  for (uint32_t i : s.indices) ASSERT_LT(i, s.vertices.size());
}

TEST_F(Sponza, LoadTime) {
  // Generous: a gross regression (e.g. per-vertex allocations) would show, machine noise not.
  EXPECT_LT(sponza().seconds, 10.0);
}

}  // namespace
