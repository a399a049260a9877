// Patches: patch size for a count, the refined render mesh, patch grouping (thin walls, creases,
// degenerate triangles, odd topology), Morton order, samples and vertex weights, scale
// invariance, bad arguments, progress and cancellation.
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

TEST(GiPatches, CornellCountsNearTarget) {
  const Scene source = cornell();
  for (uint32_t target : {1024u, 4096u}) {
    Baked b = bake(source, target);
    std::printf(
        "Cornell target %u: patch size %.2f mm, %zu -> %zu triangles, %zu patches, refine %.3f s, build %.3f "
        "s\n",
        target, b.size, source.triangleCount(), b.render.triangleCount(), b.patches.size(), b.refineSeconds,
        b.buildSeconds);
    EXPECT_GT(b.patches.size(), 0.7 * target);
    EXPECT_LT(b.patches.size(), 1.3 * target);
    // Patch areas: no slivers are left over (the box has no small separate parts), and none
    // is a runaway merge (except the luminaire, two big triangles kept whole).
    for (const Patch& p : b.patches.patches) {
      if (p.emission == glm::vec3(0) && p.normal.y < -0.99f && p.centre.y > 548.0f && p.centre.y < 548.5f)
        continue;
      EXPECT_GE(p.area, 0.5f * b.size * b.size);
      EXPECT_LT(p.area, 2.0f * b.size * b.size);
    }
  }
}

TEST(GiPatches, CornellPatchSetIsValid) {
  const Scene source = cornell();
  for (uint32_t target : {1024u, 4096u}) {
    SCOPED_TRACE(target);
    Baked b = bake(source, target, target == 1024 ? 16 : 4);
    expectValid(b.render, b.patches, b.size);
    EXPECT_NEAR(totalArea(b.render), totalArea(source), 1e-5 * totalArea(source));
  }
}

TEST(GiPatches, RefinedEdgesAtMostPatchSize) {
  const Scene source = cornell();
  for (uint32_t target : {64u, 1024u, 4096u}) {
    SCOPED_TRACE(target);
    float size = patchSizeForCount(source, target);
    Scene render = refineScene(source, size);
    ASSERT_EQ(render.primitives.size(), source.primitives.size());
    EXPECT_EQ(render.materials.size(), source.materials.size());
    EXPECT_EQ(render.lights, source.lights);
    EXPECT_EQ(render.bounds.min, source.bounds.min);
    EXPECT_EQ(render.bounds.max, source.bounds.max);
    EXPECT_EQ(render.source, source.source);
    EXPECT_GT(render.triangleCount(), source.triangleCount());
    size_t covered = 0;
    for (size_t p = 0; p < render.primitives.size(); ++p) {
      const scene::Primitive &r = render.primitives[p], &s = source.primitives[p];
      EXPECT_EQ(r.material, s.material);
      EXPECT_EQ(r.name, s.name);
      EXPECT_EQ(r.areaLight, s.areaLight);
      EXPECT_EQ(r.firstIndex, covered);
      covered += r.indexCount;
      double ra = 0, sa = 0;
      for (uint32_t t = r.firstIndex / 3; t < (r.firstIndex + r.indexCount) / 3; ++t) {
        ra += triArea(render, t);
        if (!r.areaLight) {
          EXPECT_LE(maxEdge(render, t), 1.01f * size) << r.name;
        }
        // Interpolated normals stay unit and agree with the flat faces of the box.
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(glm::length(render.vertices[render.indices[3 * t + k]].normal), 1.0f, 1e-5f);
      }
      for (uint32_t t = s.firstIndex / 3; t < (s.firstIndex + s.indexCount) / 3; ++t)
        sa += triArea(source, t);
      EXPECT_NEAR(ra, sa, 1e-5 * sa) << r.name;
      if (r.areaLight) {  // untouched: the renderer relies on its two triangles
        ASSERT_EQ(r.indexCount, s.indexCount);
        for (uint32_t i = 0; i < r.indexCount; ++i)
          EXPECT_EQ(render.vertices[render.indices[r.firstIndex + i]].position,
                    source.vertices[source.indices[s.firstIndex + i]].position);
      }
    }
    EXPECT_EQ(covered, render.indices.size());
    // Shared edges stay shared: the refined floor (one planar quad, flat normals) is one
    // connected surface, so its vertex count is about that of a grid, not of a triangle soup.
    const scene::Primitive& floor = render.primitives[0];
    std::vector<uint32_t> used(render.indices.begin() + floor.firstIndex,
                               render.indices.begin() + floor.firstIndex + floor.indexCount);
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    EXPECT_LT(used.size(), floor.indexCount / 3) << "refined floor is not welded";
  }
}

TEST(GiPatches, SmallTrianglesAreCopiedAndDeterministic) {
  const Scene source = cornell();
  Scene render = refineScene(source, 1e4f);  // larger than every edge
  ASSERT_EQ(render.triangleCount(), source.triangleCount());
  for (size_t i = 0; i < source.indices.size(); ++i) {
    const Vertex &a = render.vertices[render.indices[i]], &b = source.vertices[source.indices[i]];
    EXPECT_EQ(a.position, b.position);
    EXPECT_EQ(a.normal, b.normal);
    EXPECT_EQ(a.uv, b.uv);
  }
  // Same input, same output, bit for bit.
  float size = patchSizeForCount(source, 1024);
  Scene r1 = refineScene(source, size), r2 = refineScene(source, size);
  ASSERT_EQ(r1.indices, r2.indices);
  ASSERT_EQ(r1.vertices.size(), r2.vertices.size());
  for (size_t v = 0; v < r1.vertices.size(); ++v) ASSERT_EQ(r1.vertices[v].position, r2.vertices[v].position);
  PatchSet p1 = buildPatches(r1, size, {}), p2 = buildPatches(r2, size, {});
  ASSERT_EQ(p1.triangles, p2.triangles);
  ASSERT_EQ(p1.trianglePatch, p2.trianglePatch);
  for (size_t i = 0; i < p1.samples.size(); ++i) ASSERT_EQ(p1.samples[i].position, p2.samples[i].position);
}

TEST(GiPatches, PatchSizeForCount) {
  Scene s = oneMaterial();
  addQuad(s, {0, 0, 0}, {2, 0, 0}, {0, 0, -8}, 0);  // 16 square units
  EXPECT_FLOAT_EQ(patchSizeForCount(s, 1), 4.0f);
  EXPECT_FLOAT_EQ(patchSizeForCount(s, 16), 1.0f);
  EXPECT_FLOAT_EQ(patchSizeForCount(s, 64), 0.5f);
  // The plain quad: about 2 x 8 cells of 1 (refined triangles do not follow the cell lines).
  PatchSet ps = buildPatches(refineScene(s, 1.0f), 1.0f, {});
  EXPECT_GE(ps.size(), 13u);
  EXPECT_LE(ps.size(), 20u);
  for (const Patch& p : ps.patches) {
    EXPECT_GE(p.area, 0.5f);
    EXPECT_LE(p.area, 2.0f);
    EXPECT_NEAR(p.normal.y, 1.0f, 1e-6f);
    EXPECT_NEAR(p.albedo.g, 0.6f, 1e-6f);
  }
}

TEST(GiPatches, ScaleInvariance) {
  const Scene source = cornell();
  for (uint32_t target : {1024u, 4096u}) {
    SCOPED_TRACE(target);
    const float size = patchSizeForCount(source, target);
    Scene render = refineScene(source, size);
    PatchSet ref = buildPatches(render, size, {});
    for (float k : {1e-3f, 1e3f}) {
      SCOPED_TRACE(k);
      Scene s = scaled(source, k);
      Scene r = refineScene(s, size * k);
      ASSERT_EQ(r.indices, render.indices);
      PatchSet ps = buildPatches(r, size * k, {});
      ASSERT_EQ(ps.size(), ref.size());
      EXPECT_EQ(ps.trianglePatch, ref.trianglePatch);
      for (size_t p = 0; p < ps.size(); ++p) {
        EXPECT_NEAR(ps.patches[p].area, ref.patches[p].area * k * k, 1e-4 * ref.patches[p].area * k * k);
        EXPECT_NEAR(glm::dot(ps.patches[p].normal, ref.patches[p].normal), 1.0f, 1e-5f);
      }
      for (size_t v = 0; v < ps.vertexWeights.size(); ++v)
        for (int j = 0; j < 4; ++j) {
          EXPECT_EQ(ps.vertexWeights[v].patch[j], ref.vertexWeights[v].patch[j]);
          EXPECT_NEAR(ps.vertexWeights[v].weight[j], ref.vertexWeights[v].weight[j], 1e-4f);
        }
    }
  }
}

// Two walls 1e-3 apart sharing no vertices: light must never be interpolated across.
TEST(GiPatches, ThinWallsNeverMix) {
  for (bool sameFacing : {false, true}) {
    SCOPED_TRACE(sameFacing);
    Scene s = oneMaterial();
    addQuad(s, {0, 0, 0}, {4, 0, 0}, {0, 3, 0}, 0);  // faces +z
    if (sameFacing)
      addQuad(s, {0, 0, -1e-3f}, {4, 0, 0}, {0, 3, 0}, 0);  // +z too, just behind
    else
      addQuad(s, {0, 0, -1e-3f}, {0, 3, 0}, {4, 0, 0}, 0);  // faces -z
    const float size = 0.3f;
    Scene render = refineScene(s, size);
    PatchSet ps = buildPatches(render, size, {});
    expectValid(render, ps, size);
    auto wallOfTriangle = [&](uint32_t t) { return t * 3 < render.primitives[1].firstIndex ? 0 : 1; };
    std::vector<int> patchWall(ps.size(), -1);
    for (uint32_t p = 0; p < ps.size(); ++p)
      for (uint32_t i = ps.patches[p].firstTriangle;
           i < ps.patches[p].firstTriangle + ps.patches[p].triangleCount; ++i) {
        int w = wallOfTriangle(ps.triangles[i]);
        ASSERT_TRUE(patchWall[p] == -1 || patchWall[p] == w) << "patch " << p << " spans both walls";
        patchWall[p] = w;
      }
    size_t shared = 0;
    for (uint32_t t = 0; t < render.triangleCount(); ++t)
      for (int k = 0; k < 3; ++k) {
        const VertexPatchWeights& w = ps.vertexWeights[render.indices[3 * t + k]];
        for (int j = 0; j < 4; ++j) {
          if (w.weight[j] > 0) {
            ASSERT_EQ(patchWall[w.patch[j]], wallOfTriangle(t)) << "light crosses the wall";
          }
        }
        shared += w.weight[1] > 0;
      }
    EXPECT_GT(shared, render.indices.size() / 2) << "vertices should blend several patches of their own wall";
  }
}

// An L-shaped corner (floor and wall sharing an edge): vertices on the shared edge with the
// floor's normal take light from floor patches only.
TEST(GiPatches, CreaseKeepsFacingPatchesApart) {
  Scene s = oneMaterial();
  addQuad(s, {0, 0, 0}, {0, 0, 2}, {2, 0, 0}, 0);  // floor, +y
  addQuad(s, {0, 0, 0}, {2, 0, 0}, {0, 2, 0}, 0);  // wall, +z, sharing the edge z = 0
  Scene render = refineScene(s, 0.25f);
  PatchSet ps = buildPatches(render, 0.25f, {});
  expectValid(render, ps, 0.25f);
  for (size_t v = 0; v < render.vertices.size(); ++v)
    for (int j = 0; j < 4; ++j) {
      if (ps.vertexWeights[v].weight[j] > 0) {
        EXPECT_GT(glm::dot(ps.patches[ps.vertexWeights[v].patch[j]].normal, render.vertices[v].normal),
                  0.99f);
      }
    }
}

TEST(GiPatches, BadArguments) {
  const Scene source = cornell();
  EXPECT_THROW(patchSizeForCount(source, 0), Error);
  EXPECT_THROW(patchSizeForCount(source, 2000000), Error);
  EXPECT_THROW(patchSizeForCount(Scene{}, 100), Error);
  for (float bad : {0.0f, -1.0f, NAN, INFINITY}) {
    EXPECT_THROW(refineScene(source, bad), Error) << bad;
    EXPECT_THROW(buildPatches(source, bad, {}), Error) << bad;
  }
  // 1e-4 patches on 4,050 unit triangles: far over 2^31 indices, refused before allocating.
  Scene grid = oneMaterial();
  for (int i = 0; i < 45; ++i)
    for (int j = 0; j < 45; ++j) addQuad(grid, {i, 0, j}, {1, 0, 0}, {0, 0, -1}, 0);
  try {
    refineScene(grid, 1e-4f);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("2^31"), std::string::npos) << e.what();
  }
  for (uint32_t samples : {0u, 65u}) {
    PatchOptions o;
    o.samplesPerPatch = samples;
    EXPECT_THROW(buildPatches(source, 50.0f, o), Error);
  }
  EXPECT_THROW(buildPatches(Scene{}, 1.0f, {}), Error);
  Scene broken = source;
  broken.indices[5] = uint32_t(broken.vertices.size());
  EXPECT_THROW(refineScene(broken, 50.0f), Error);
  EXPECT_THROW(buildPatches(broken, 50.0f, {}), Error);
  broken = source;
  broken.primitives[0].indexCount += 3000000;
  EXPECT_THROW(refineScene(broken, 50.0f), Error);
  broken = source;
  broken.primitives[1].material = 99;
  EXPECT_THROW(buildPatches(broken, 50.0f, {}), Error);
  broken = source;
  broken.vertices[3].position.x = NAN;
  EXPECT_THROW(refineScene(broken, 50.0f), Error);
  // Degenerate triangles (no area) alone: no patches to make.
  Scene flat = oneMaterial();
  addQuad(flat, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}, 0);
  for (Vertex& v : flat.vertices) v.normal = glm::vec3(0, 1, 0);
  EXPECT_THROW(patchSizeForCount(flat, 10), Error);
  EXPECT_THROW(buildPatches(flat, 1.0f, {}), Error);
}

// Degenerate triangles next to real ones still belong to exactly one patch.
TEST(GiPatches, DegenerateTrianglesJoinAPatch) {
  Scene s = oneMaterial();
  addQuad(s, {0, 0, 0}, {1, 0, 0}, {0, 0, -1}, 0);
  const uint32_t base = uint32_t(s.vertices.size());
  s.vertices.push_back({{1, 0, 0}, {0, 1, 0}, {0, 0}});
  s.vertices.push_back({{2, 0, 0}, {0, 1, 0}, {0, 0}});
  s.vertices.push_back({{3, 0, 0}, {0, 1, 0}, {0, 0}});  // collinear: zero area
  s.indices.insert(s.indices.end(), {base, base + 1, base + 2});
  s.primitives[0].indexCount += 3;
  PatchSet ps = buildPatches(s, 0.5f, {});
  expectValid(s, ps, 0.5f);
}

TEST(GiPatches, Sponza) {
  const std::string path = test::sharedPath("content/sponza/Sponza.gltf");
  if (path.empty()) GTEST_SKIP() << "../shared/content/sponza/Sponza.gltf not found";
  const Scene source = scene::loadScene(path);
  Baked b = bake(source, 6000, 4);
  std::printf(
      "Sponza target 6000: patch size %.4f, %zu -> %zu triangles (%zu vertices), %zu patches, refine %.2f s, "
      "build %.2f s\n",
      b.size, source.triangleCount(), b.render.triangleCount(), b.render.vertices.size(), b.patches.size(),
      b.refineSeconds, b.buildSeconds);
  EXPECT_GE(b.patches.size(), 4000u);
  EXPECT_LE(b.patches.size(), 8000u);
  EXPECT_LT(b.refineSeconds + b.buildSeconds,
            30.0);  // about 10 s on 2 cores expected; generous for loaded CI
  // Basic validity, cheaply (the full expectValid is slow on 10^5 patches' samples).
  const PatchSet& ps = b.patches;
  ASSERT_EQ(ps.trianglePatch.size(), b.render.triangleCount());
  double areaSum = 0;
  for (uint32_t p = 0; p < ps.size(); ++p) {
    areaSum += ps.patches[p].area;
    EXPECT_NEAR(glm::length(ps.patches[p].normal), 1.0f, 1e-5f);
    for (uint32_t i = ps.patches[p].firstTriangle;
         i < ps.patches[p].firstTriangle + ps.patches[p].triangleCount; ++i)
      ASSERT_EQ(ps.trianglePatch[ps.triangles[i]], p);
    EXPECT_TRUE(glm::all(glm::greaterThanEqual(ps.patches[p].albedo, glm::vec3(0))) &&
                glm::all(glm::lessThanEqual(ps.patches[p].albedo, glm::vec3(1))));
  }
  EXPECT_NEAR(areaSum, totalArea(b.render), 1e-4 * areaSum);
  const scene::Bounds bounds = meshBounds(b.render);
  for (uint32_t p = 1; p < ps.size(); ++p)
    ASSERT_LE(orderKey(ps.patches[p - 1], bounds), orderKey(ps.patches[p], bounds));
  size_t blended = 0;
  for (const VertexPatchWeights& w : ps.vertexWeights) {
    float sum = w.weight[0] + w.weight[1] + w.weight[2] + w.weight[3];
    ASSERT_NEAR(sum, 1.0f, 1e-5f);
    for (int j = 0; j < 4; ++j) ASSERT_LT(w.patch[j], ps.size());
    blended += w.weight[1] > 0;
  }
  std::printf("Sponza: %.1f %% of vertices blend several patches\n",
              100.0 * blended / ps.vertexWeights.size());
}

// Topology OpenSubdiv may dislike: a face and its reversed twin on the same vertices, and a
// fin (three faces on one edge). Refinement keeps area and edge length anyway.
TEST(GiPatches, NonManifoldTopologyRefines) {
  Scene s = oneMaterial();
  addQuad(s, {0, 0, 0}, {1, 0, 0}, {0, 0, -1}, 0);
  for (uint32_t i : {0u, 2u, 1u, 0u, 3u, 2u, 0u, 1u, 4u}) s.indices.push_back(i);
  s.vertices.push_back({{0.5f, 1, 0}, {0, 0, 1}, {0, 0}});
  s.primitives[0].indexCount = uint32_t(s.indices.size());
  Scene render = refineScene(s, 0.1f);
  EXPECT_NEAR(totalArea(render), totalArea(s), 1e-5 * totalArea(s));
  for (size_t t = 0; t < render.triangleCount(); ++t) EXPECT_LE(maxEdge(render, t), 0.101f);
  PatchSet ps = buildPatches(render, 0.1f, {});
  expectValid(render, ps, 0.1f);
}

TEST(GiPatches, ProgressAndCancellation) {
  const Scene source = cornell();
  const float size = patchSizeForCount(source, 1024);
  std::map<std::string, std::vector<double>> seen;
  Progress progress;
  progress.report = [&](const std::string& stage, double f) { seen[stage].push_back(f); };
  Scene render = refineScene(source, size, progress);
  buildPatches(render, size, {}, progress);
  for (const char* stage : {"refine", "patches"}) {
    ASSERT_GE(seen[stage].size(), 2u) << stage;
    EXPECT_EQ(seen[stage].back(), 1.0) << stage;
    for (double f : seen[stage]) EXPECT_TRUE(f >= 0 && f <= 1) << stage;
  }
  std::atomic<bool> cancel{true};
  progress.cancel = &cancel;
  EXPECT_THROW(refineScene(source, size, progress), Cancelled);
  EXPECT_THROW(buildPatches(render, size, {}, progress), Cancelled);
}

}  // namespace
}  // namespace bounce::bake
