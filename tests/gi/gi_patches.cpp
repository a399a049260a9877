// Patches: patch size for a count, the refined render mesh, patch grouping and attributes,
// Morton order, samples and vertex weights (including thin walls and scale invariance).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>

#include "engine/bake/patches.h"
#include "engine/error.h"
#include "tests/support/vulkan_test.h"

namespace bounce::bake {
namespace {

using scene::Scene;
using scene::Vertex;

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

double triArea(const Scene& s, size_t t) {
  glm::dvec3 a = s.vertices[s.indices[3 * t]].position, b = s.vertices[s.indices[3 * t + 1]].position,
             c = s.vertices[s.indices[3 * t + 2]].position;
  return 0.5 * glm::length(glm::cross(b - a, c - a));
}
double totalArea(const Scene& s) {
  double a = 0;
  for (size_t t = 0; t < s.triangleCount(); ++t) a += triArea(s, t);
  return a;
}
float maxEdge(const Scene& s, size_t t) {
  float m = 0;
  for (int k = 0; k < 3; ++k)
    m = std::max(m, glm::length(s.vertices[s.indices[3 * t + k]].position -
                                s.vertices[s.indices[3 * t + (k + 1) % 3]].position));
  return m;
}

// Components by shared positions, computed independently of the implementation.
std::vector<uint32_t> vertexComponents(const Scene& s) {
  std::vector<uint32_t> parent(s.vertices.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto unite = [&](uint32_t a, uint32_t b) { parent[find(a)] = find(b); };
  std::map<std::array<float, 3>, uint32_t> byPosition;
  for (uint32_t v = 0; v < s.vertices.size(); ++v) {
    const glm::vec3& p = s.vertices[v].position;
    auto [it, inserted] = byPosition.try_emplace({p.x + 0.0f, p.y + 0.0f, p.z + 0.0f}, v);
    if (!inserted) unite(v, it->second);
  }
  for (size_t i = 0; i < s.indices.size(); i += 3)
    unite(s.indices[i], s.indices[i + 1]), unite(s.indices[i], s.indices[i + 2]);
  std::vector<uint32_t> c(s.vertices.size());
  for (uint32_t v = 0; v < c.size(); ++v) c[v] = find(v);
  return c;
}

uint64_t morton(glm::vec3 c, const scene::Bounds& b) {  // the documented order, written again
  uint64_t code = 0;
  for (int axis = 0; axis < 3; ++axis) {
    double t = (double(c[axis]) - b.min[axis]) / (double(b.max[axis]) - b.min[axis]);
    uint64_t q = std::min<uint64_t>(uint64_t(std::clamp(t, 0.0, 1.0) * 2097152.0), 2097151);
    for (int bit = 0; bit < 21; ++bit) code |= ((q >> bit) & 1) << (3 * bit + axis);
  }
  return code;
}

// The documented sort key, written again: facing (2 * dominant axis + positive), then Morton.
uint64_t orderKey(const bake::Patch& p, const scene::Bounds& b) {
  const glm::vec3 a = glm::abs(p.normal);
  const int axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
  const uint64_t facing = 2 * axis + (p.normal[axis] > 0 ? 1 : 0);
  return facing << 61 | morton(p.centre, b) >> 2;
}

// Everything that must hold for any patch set of any render mesh.
void expectValid(const Scene& render, const PatchSet& ps, float patchSize) {
  const size_t nt = render.triangleCount(), np = ps.size();
  ASSERT_GT(np, 0u);
  EXPECT_EQ(ps.patchSize, patchSize);
  // Every triangle in exactly one patch; trianglePatch agrees with the ranges.
  ASSERT_EQ(ps.triangles.size(), nt);
  ASSERT_EQ(ps.trianglePatch.size(), nt);
  std::vector<int> seen(nt, 0);
  uint32_t expectedFirst = 0;
  double areaSum = 0;
  for (uint32_t p = 0; p < np; ++p) {
    const Patch& patch = ps.patches[p];
    ASSERT_EQ(patch.firstTriangle, expectedFirst) << "patch " << p;
    ASSERT_GT(patch.triangleCount, 0u);
    expectedFirst += patch.triangleCount;
    double a = 0;
    for (uint32_t i = patch.firstTriangle; i < patch.firstTriangle + patch.triangleCount; ++i) {
      uint32_t t = ps.triangles[i];
      ASSERT_LT(t, nt);
      seen[t]++;
      ASSERT_EQ(ps.trianglePatch[t], p);
      a += triArea(render, t);
    }
    EXPECT_NEAR(patch.area, a, 1e-4 * a) << "patch " << p;
    EXPECT_GT(patch.area, 0.0f);
    areaSum += patch.area;
    EXPECT_NEAR(glm::length(patch.normal), 1.0f, 1e-5f) << "patch " << p;
    for (int c = 0; c < 3; ++c) {
      EXPECT_TRUE(patch.albedo[c] >= 0 && patch.albedo[c] <= 1) << "patch " << p;
      EXPECT_TRUE(std::isfinite(patch.emission[c]) && patch.emission[c] >= 0);
      EXPECT_TRUE(std::isfinite(patch.centre[c]));
    }
    EXPECT_LT(patch.material, render.materials.size());
  }
  EXPECT_EQ(expectedFirst, nt);
  for (size_t t = 0; t < nt; ++t) ASSERT_EQ(seen[t], 1) << "triangle " << t;
  const double total = totalArea(render);
  EXPECT_NEAR(areaSum, total, 1e-4 * total);

  // By facing, then Morton order of the centres over the render mesh's vertex bounds.
  scene::Bounds b;
  for (const Vertex& v : render.vertices) b.extend(v.position);
  for (uint32_t p = 1; p < np; ++p)
    ASSERT_LE(orderKey(ps.patches[p - 1], b), orderKey(ps.patches[p], b)) << "patch " << p;

  // Samples: on the patch's triangles, unit normals on the patch's side.
  ASSERT_EQ(ps.samples.size(), np * ps.samplesPerPatch);
  for (uint32_t p = 0; p < np; ++p) {
    const Patch& patch = ps.patches[p];
    for (uint32_t k = 0; k < ps.samplesPerPatch; ++k) {
      const PatchSample& s = ps.samples[p * ps.samplesPerPatch + k];
      EXPECT_NEAR(glm::length(s.normal), 1.0f, 1e-4f);
      EXPECT_GE(glm::dot(s.normal, patch.normal), 0.0f);
      // Closest patch triangle (point-in-triangle via barycentric area sums).
      double best = 1e30;
      for (uint32_t i = patch.firstTriangle; i < patch.firstTriangle + patch.triangleCount; ++i) {
        size_t t = ps.triangles[i];
        glm::dvec3 a = render.vertices[render.indices[3 * t]].position,
                   bb = render.vertices[render.indices[3 * t + 1]].position,
                   c = render.vertices[render.indices[3 * t + 2]].position, x = s.position;
        double whole = glm::length(glm::cross(bb - a, c - a));
        double parts = glm::length(glm::cross(bb - x, c - x)) + glm::length(glm::cross(c - x, a - x)) +
                       glm::length(glm::cross(a - x, bb - x));
        best = std::min(best, (parts - whole) / std::max(whole, 1e-30));
      }
      ASSERT_LT(best, 1e-3) << "sample " << k << " of patch " << p << " is not on its triangles";
    }
  }

  // Vertex weights: up to 4 patches, sum 1, facing the vertex normal, same surface, near.
  ASSERT_EQ(ps.vertexWeights.size(), render.vertices.size());
  // A patch lies on one surface (or, for clutter, on several small separate ones).
  std::vector<uint32_t> comp = vertexComponents(render);
  std::vector<std::vector<uint32_t>> patchComps(np);
  for (uint32_t p = 0; p < np; ++p) {
    for (uint32_t i = ps.patches[p].firstTriangle;
         i < ps.patches[p].firstTriangle + ps.patches[p].triangleCount; ++i)
      patchComps[p].push_back(comp[render.indices[3 * ps.triangles[i]]]);
    std::sort(patchComps[p].begin(), patchComps[p].end());
    patchComps[p].erase(std::unique(patchComps[p].begin(), patchComps[p].end()), patchComps[p].end());
  }
  std::vector<bool> used(render.vertices.size(), false);
  std::vector<std::vector<uint32_t>> ownPatches(render.vertices.size());
  for (size_t i = 0; i < render.indices.size(); ++i) {
    used[render.indices[i]] = true;
    ownPatches[render.indices[i]].push_back(ps.trianglePatch[i / 3]);
  }
  for (size_t v = 0; v < render.vertices.size(); ++v) {
    const VertexPatchWeights& w = ps.vertexWeights[v];
    float sum = 0;
    int nonzero = 0;
    for (int k = 0; k < 4; ++k) {
      ASSERT_TRUE(w.weight[k] >= 0 && w.weight[k] <= 1) << "vertex " << v;
      ASSERT_LT(w.patch[k], np);
      sum += w.weight[k];
      if (w.weight[k] == 0) continue;
      ++nonzero;
      if (!used[v]) continue;
      const Patch& p = ps.patches[w.patch[k]];
      EXPECT_TRUE(std::binary_search(patchComps[w.patch[k]].begin(), patchComps[w.patch[k]].end(), comp[v]))
          << "vertex " << v << " takes light from another surface";
      if (w.weight[k] < 1) {  // a lone fallback patch may face otherwise
        EXPECT_GT(glm::dot(p.normal, glm::normalize(render.vertices[v].normal)), 0.5f) << "vertex " << v;
      }
      const bool own =
          std::find(ownPatches[v].begin(), ownPatches[v].end(), w.patch[k]) != ownPatches[v].end();
      if (!own) {
        EXPECT_LT(glm::length(p.centre - render.vertices[v].position), 1.5f * patchSize) << "vertex " << v;
      }
    }
    EXPECT_GE(nonzero, 1);
    EXPECT_NEAR(sum, 1.0f, 1e-5f) << "vertex " << v;
  }
}

Scene cornell() { return scene::loadScene(scene::builtinCornellBoxPath()); }

struct Baked {
  float size = 0;
  Scene render;
  PatchSet patches;
  double refineSeconds = 0, buildSeconds = 0;
};
Baked bake(const Scene& source, uint32_t target, uint32_t samples = 8) {
  Baked b;
  b.size = patchSizeForCount(source, target);
  auto t0 = std::chrono::steady_clock::now();
  b.render = refineScene(source, b.size);
  b.refineSeconds = seconds(t0);
  t0 = std::chrono::steady_clock::now();
  PatchOptions o;
  o.samplesPerPatch = samples;
  b.patches = buildPatches(b.render, b.size, o);
  b.buildSeconds = seconds(t0);
  return b;
}

// A quad (two triangles) with corner o and edges u, v, facing cross(u, v); one primitive.
void addQuad(Scene& s, glm::vec3 o, glm::vec3 u, glm::vec3 v, uint32_t material, bool areaLight = false,
             glm::vec2 uvScale = glm::vec2(1)) {
  const glm::vec3 n = glm::normalize(glm::cross(u, v));
  const uint32_t base = uint32_t(s.vertices.size());
  s.vertices.push_back({o, n, {0, 0}});
  s.vertices.push_back({o + u, n, {uvScale.x, 0}});
  s.vertices.push_back({o + u + v, n, {uvScale.x, uvScale.y}});
  s.vertices.push_back({o + v, n, {0, uvScale.y}});
  scene::Primitive p;
  p.firstIndex = uint32_t(s.indices.size());
  p.indexCount = 6;
  p.material = material;
  p.name = "quad" + std::to_string(s.primitives.size());
  p.areaLight = areaLight;
  for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) s.indices.push_back(base + i);
  s.primitives.push_back(p);
  for (int k = 0; k < 4; ++k) s.bounds.extend(s.vertices[base + k].position);
}

Scene oneMaterial() {
  Scene s;
  scene::Material m;
  m.baseColorFactor = glm::vec4(0.5f, 0.6f, 0.7f, 1);
  m.meanAlbedo = glm::vec3(0.5f, 0.6f, 0.7f);
  s.materials.push_back(m);
  return s;
}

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

// A 16 x 16 texture of pseudo-random sRGB texels with a known mean linear colour.
scene::Texture testTexture(glm::dvec3* meanLinear, bool halfTransparent = false) {
  scene::Texture t;
  t.name = "test";
  t.width = t.height = 16;
  t.rgba8.resize(16 * 16 * 4);
  uint32_t state = 12345;
  glm::dvec3 sum(0);
  double weight = 0;
  for (int i = 0; i < 256; ++i) {
    for (int c = 0; c < 3; ++c) {
      state = state * 1664525u + 1013904223u;
      t.rgba8[4 * i + c] = uint8_t(state >> 24);
    }
    bool opaque = !halfTransparent || (i % 16) < 8;  // left half covered
    t.rgba8[4 * i + 3] = opaque ? 255 : 0;
    if (!opaque) continue;
    for (int c = 0; c < 3; ++c) {
      double v = t.rgba8[4 * i + c] / 255.0;
      sum[c] += v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
    }
    weight += 1;
  }
  *meanLinear = sum / weight;
  return t;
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

Scene scaled(const Scene& s, float k) {
  Scene out = s;
  for (Vertex& v : out.vertices) v.position *= k;
  out.bounds.min *= k, out.bounds.max *= k;
  return out;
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

}  // namespace
}  // namespace bounce::bake

namespace bounce::bake {
namespace {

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

}  // namespace
}  // namespace bounce::bake

namespace bounce::bake {
namespace {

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
