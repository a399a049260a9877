// The built-in Cornell Box (content/cornell-box.gltf) against the published Cornell Box data
// (Cornell University Program of Computer Graphics; docs/design.md, "The built-in Cornell Box").
#include "engine/scene/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

using namespace bounce::scene;

namespace {

const Scene& cornell() {
  static const Scene scene = loadScene(builtinCornellBoxPath());
  return scene;
}

void expectNear(glm::vec3 actual, glm::vec3 expected, float tolerance, const char* what) {
  EXPECT_LE(glm::length(actual - expected), tolerance)
      << what << ": (" << actual.x << ", " << actual.y << ", " << actual.z << ") vs (" << expected.x
      << ", " << expected.y << ", " << expected.z << ")";
}

const Primitive& primitiveNamed(const std::string& mesh) {
  for (const Primitive& p : cornell().primitives)
    if (p.name == mesh + "/0") return p;
  ADD_FAILURE() << "no primitive " << mesh;
  return cornell().primitives.at(0);
}

struct Triangle {
  glm::vec3 p[3];
  glm::vec3 normals[3];
  glm::vec3 centroid() const { return (p[0] + p[1] + p[2]) / 3.0f; }
  glm::vec3 geometricNormal() const { return glm::normalize(glm::cross(p[1] - p[0], p[2] - p[0])); }
  float area() const { return 0.5f * glm::length(glm::cross(p[1] - p[0], p[2] - p[0])); }
};

std::vector<Triangle> trianglesOf(const Primitive& prim) {
  const Scene& s = cornell();
  std::vector<Triangle> out;
  for (uint32_t i = prim.firstIndex; i < prim.firstIndex + prim.indexCount; i += 3) {
    Triangle t;
    for (int k = 0; k < 3; ++k) {
      t.p[k] = s.vertices[s.indices[i + k]].position;
      t.normals[k] = s.vertices[s.indices[i + k]].normal;
    }
    out.push_back(t);
  }
  return out;
}

TEST(CornellBox, LoadsWithoutWarnings) {
  EXPECT_TRUE(cornell().warnings.empty()) << cornell().warnings.front();
  EXPECT_EQ(cornell().droppedDegenerateTriangles, 0u);
}

TEST(CornellBox, TriangleCount) {
  // 5 walls x 2 + 2 blocks x 5 faces x 2 (no bottoms) + light 2
  EXPECT_EQ(cornell().triangleCount(), 32u);
  EXPECT_EQ(cornell().primitives.size(), 8u);
}

TEST(CornellBox, PublishedCamera) {
  ASSERT_EQ(cornell().cameras.size(), 1u);
  const Camera& c = cornell().cameras[0];
  expectNear(c.position, {278, 273, -800}, 1e-3f, "position");
  expectNear(c.forward, {0, 0, 1}, 1e-6f, "forward");
  expectNear(c.up, {0, 1, 0}, 1e-6f, "up");
  EXPECT_NEAR(glm::degrees(c.yfov), 39.3077f, 1e-4f);
  EXPECT_FLOAT_EQ(c.aspect, 1.0f);
}

TEST(CornellBox, MitsubaRgbMaterials) {
  std::map<std::string, glm::vec3> expected = {{"white", {0.885809f, 0.698859f, 0.666422f}},
                                               {"green", {0.105421f, 0.37798f, 0.076425f}},
                                               {"red", {0.570068f, 0.0430135f, 0.0443706f}}};
  for (const Primitive& p : cornell().primitives) {
    const Material& m = cornell().materials.at(p.material);
    std::string mesh = p.name.substr(0, p.name.find('/'));
    std::string want = mesh == "leftWall" ? "red" : mesh == "rightWall" ? "green" : mesh == "light" ? "light" : "white";
    EXPECT_EQ(m.name, want) << mesh;
    if (want == "light") {
      expectNear(m.emissive, {18.387f, 10.9873f, 2.75357f}, 1e-4f, "light radiance");
      continue;
    }
    expectNear(glm::vec3(m.baseColorFactor), expected[want], 1e-6f, want.c_str());
    expectNear(m.meanAlbedo, expected[want], 1e-6f, "mean albedo");
    expectNear(m.emissive, glm::vec3(0), 0.0f, "walls do not emit");
  }
}

TEST(CornellBox, AreaLight) {
  ASSERT_EQ(cornell().lights.size(), 1u);
  const Light& l = cornell().lights[0];
  EXPECT_EQ(l.type, LightType::Area);
  expectNear(l.position, {278, 548.3f, 279.5f}, 1e-3f, "centre");
  expectNear(l.direction, {0, -1, 0}, 1e-6f, "normal");
  EXPECT_NEAR(l.area(), 13650.0f, 0.05f);  // 130 mm x 105 mm = 0.01365 m^2
  float u = glm::length(l.extentU), v = glm::length(l.extentV);
  EXPECT_NEAR(std::max(u, v), 65.0f, 1e-3f);
  EXPECT_NEAR(std::min(u, v), 52.5f, 1e-3f);
  expectNear(glm::normalize(glm::cross(l.extentU, l.extentV)), l.direction, 1e-6f, "extent handedness");
  expectNear(l.color * l.intensity, {18.387f, 10.9873f, 2.75357f}, 1e-4f, "radiance");
  // The quad also stays in the triangle list, facing down.
  for (const Triangle& t : trianglesOf(primitiveNamed("light"))) expectNear(t.geometricNormal(), {0, -1, 0}, 1e-6f, "light face");
}

TEST(CornellBox, Bounds) {
  expectNear(cornell().bounds.min, {0, 0, 0}, 1e-4f, "min");
  expectNear(cornell().bounds.max, {556, 548.8f, 559.2f}, 1e-3f, "max");
}

TEST(CornellBox, WallsFaceIntoTheBox) {
  const glm::vec3 inside(278, 274.4f, 279.6f);
  for (const char* wall : {"floor", "ceiling", "backWall", "leftWall", "rightWall"}) {
    for (const Triangle& t : trianglesOf(primitiveNamed(wall))) {
      glm::vec3 toInside = glm::normalize(inside - t.centroid());
      EXPECT_GT(glm::dot(t.geometricNormal(), toInside), 0.5f) << wall;
      for (glm::vec3 n : t.normals) EXPECT_NEAR(glm::dot(n, t.geometricNormal()), 1.0f, 1e-6f) << wall << ": flat normals";
    }
  }
}

TEST(CornellBox, BlockFacesPointOutOfTheBlocks) {
  for (const char* block : {"shortBlock", "tallBlock"}) {
    std::vector<Triangle> tris = trianglesOf(primitiveNamed(block));
    ASSERT_EQ(tris.size(), 10u) << block << ": top and four sides, no bottom";
    glm::vec3 centre(0);
    for (const Triangle& t : tris) centre += t.centroid();
    centre /= float(tris.size());
    for (const Triangle& t : tris) EXPECT_GT(glm::dot(t.geometricNormal(), t.centroid() - centre), 0.0f) << block;
  }
}

TEST(CornellBox, SurfaceAreasMatchTheReference) {
  std::map<std::string, float> m2 = {{"floor", 0.30823f}, {"ceiling", 0.31092f}, {"backWall", 0.30338f},
                                     {"rightWall", 0.30689f}, {"leftWall", 0.30690f}, {"light", 0.01365f}};
  for (const auto& [mesh, area] : m2) {
    double sum = 0;
    for (const Triangle& t : trianglesOf(primitiveNamed(mesh))) sum += t.area();
    EXPECT_NEAR(sum * 1e-6, area, 6e-6) << mesh;
  }
}

TEST(CornellBox, HashIsStable) {
  EXPECT_EQ(hashScene(cornell()), hashScene(loadScene(builtinCornellBoxPath())));
}

}  // namespace
