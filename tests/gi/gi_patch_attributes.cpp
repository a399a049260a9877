// Patch attributes: emission of area lights and emissive materials, and the albedo of textured
// (and alpha-masked) surfaces as the texture's mean.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>

#include "engine/bake/patches.h"
#include "engine/error.h"
#include "tests/gi/patch_test.h"
#include "tests/support/vulkan_test.h"

namespace bounce::bake {
namespace {

TEST(GiPatches, EmissionOfLightsAndEmissiveMaterials) {
  // Cornell: the luminaire is an area light, shaded analytically: no emission in radiosity.
  Baked b = bake(cornell(), 1024, 1);
  size_t lightPatches = 0;
  for (uint32_t p = 0; p < b.patches.size(); ++p) {
    const Patch& patch = b.patches.patches[p];
    bool light = false;
    for (const scene::Primitive& prim : b.render.primitives)
      if (prim.areaLight && b.patches.triangles[patch.firstTriangle] * 3 >= prim.firstIndex &&
          b.patches.triangles[patch.firstTriangle] * 3 < prim.firstIndex + prim.indexCount)
        light = true;
    if (!light) {
      EXPECT_EQ(patch.emission, glm::vec3(0));
      continue;
    }
    ++lightPatches;
    EXPECT_EQ(patch.emission, glm::vec3(0));
    EXPECT_NEAR(patch.normal.y, -1.0f, 1e-5f);
    // A light patch holds only light triangles.
    for (uint32_t i = patch.firstTriangle; i < patch.firstTriangle + patch.triangleCount; ++i)
      EXPECT_TRUE(b.render.primitives.back().areaLight &&
                  b.patches.triangles[i] * 3 >= b.render.primitives.back().firstIndex);
  }
  EXPECT_GE(lightPatches, 1u);
  EXPECT_LE(lightPatches, 4u);

  // An emissive material on an ordinary surface emits pi * Le; its area-light twin does not.
  Scene s = oneMaterial();
  scene::Material glow;
  glow.emissive = glm::vec3(2.0f, 3.0f, 0.5f);
  s.materials.push_back(glow);
  addQuad(s, {0, 0, 0}, {1, 0, 0}, {0, 0, -1}, 1);
  addQuad(s, {0, 2, 0}, {1, 0, 0}, {0, 0, 1}, 1, /*areaLight=*/true);
  addQuad(s, {3, 0, 0}, {1, 0, 0}, {0, 0, -1}, 0);
  Scene render = refineScene(s, 0.25f);
  PatchSet ps = buildPatches(render, 0.25f, {});
  expectValid(render, ps, 0.25f);
  size_t emitting = 0;
  for (const Patch& p : ps.patches) {
    if (p.centre.x < 1.5f && p.centre.y < 1) {
      ++emitting;
      EXPECT_NEAR(p.emission.r, float(M_PI) * 2.0f, 1e-5f);
      EXPECT_NEAR(p.emission.g, float(M_PI) * 3.0f, 1e-5f);
      EXPECT_NEAR(p.emission.b, float(M_PI) * 0.5f, 1e-5f);
      EXPECT_EQ(p.material, 1u);
    } else {
      EXPECT_EQ(p.emission, glm::vec3(0));
    }
  }
  EXPECT_EQ(emitting, 16u);
}

TEST(GiPatches, TexturedQuadAlbedoIsTextureMean) {
  glm::dvec3 mean;
  Scene s;
  s.textures.push_back(testTexture(&mean));
  scene::Material m;
  m.baseColorFactor = glm::vec4(0.8f, 1.0f, 0.5f, 1);
  m.baseColorTexture = 0;
  s.materials.push_back(m);
  addQuad(s, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0);
  const glm::dvec3 expected = mean * glm::dvec3(0.8, 1.0, 0.5);
  // One patch over the whole quad.
  {
    Scene render = refineScene(s, 2.0f);
    PatchSet ps = buildPatches(render, 2.0f, {});
    ASSERT_EQ(ps.size(), 1u);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(ps.patches[0].albedo[c], expected[c], 1e-2) << c;
  }
  // Refined: the area-weighted mean of the patches is the texture's mean; patches differ.
  {
    Scene render = refineScene(s, 0.25f);
    PatchSet ps = buildPatches(render, 0.25f, {});
    expectValid(render, ps, 0.25f);
    glm::dvec3 sum(0);
    double area = 0, spread = 0;
    for (const Patch& p : ps.patches) {
      sum += double(p.area) * glm::dvec3(p.albedo), area += p.area;
      spread = std::max(spread, std::abs(double(p.albedo.r) - expected.r));
    }
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum[c] / area, expected[c], 1e-2) << c;
    EXPECT_GT(spread, 0.02) << "patches should see different parts of the texture";
  }
  // Tiled 3 x 3 times: the same mean.
  {
    Scene tiled;
    tiled.textures = s.textures;
    tiled.materials = s.materials;
    addQuad(tiled, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0, false, glm::vec2(3));
    PatchSet ps = buildPatches(refineScene(tiled, 2.0f), 2.0f, {});
    ASSERT_EQ(ps.size(), 1u);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(ps.patches[0].albedo[c], expected[c], 1e-2) << c;
  }
  // Alpha mask: only the covered half counts (as Material::meanAlbedo weights texels).
  {
    glm::dvec3 halfMean;
    Scene masked;
    masked.textures.push_back(testTexture(&halfMean, true));
    scene::Material mm;
    mm.baseColorTexture = 0;
    mm.alphaMode = scene::AlphaMode::Mask;
    masked.materials.push_back(mm);
    addQuad(masked, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0);
    PatchSet ps = buildPatches(refineScene(masked, 2.0f), 2.0f, {});
    ASSERT_EQ(ps.size(), 1u);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(ps.patches[0].albedo[c], halfMean[c], 1.5e-2) << c;
  }
}

}  // namespace
}  // namespace bounce::bake
