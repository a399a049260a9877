#pragma once
// What the patch tests share (tests/gi/gi_patch*.cpp): mesh measures, the validity of a patch
// set against its render mesh, a refine-and-build helper, hand-built quads, a test texture.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "engine/bake/patches.h"

namespace bounce::bake {

using scene::Scene;
using scene::Vertex;

inline double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

inline double triArea(const Scene& s, size_t t) {
  glm::dvec3 a = s.vertices[s.indices[3 * t]].position, b = s.vertices[s.indices[3 * t + 1]].position,
             c = s.vertices[s.indices[3 * t + 2]].position;
  return 0.5 * glm::length(glm::cross(b - a, c - a));
}
inline double totalArea(const Scene& s) {
  double a = 0;
  for (size_t t = 0; t < s.triangleCount(); ++t) a += triArea(s, t);
  return a;
}
inline float maxEdge(const Scene& s, size_t t) {
  float m = 0;
  for (int k = 0; k < 3; ++k)
    m = std::max(m, glm::length(s.vertices[s.indices[3 * t + k]].position -
                                s.vertices[s.indices[3 * t + (k + 1) % 3]].position));
  return m;
}

// Components by shared positions, computed independently of the implementation.
inline std::vector<uint32_t> vertexComponents(const Scene& s) {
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

inline uint64_t morton(glm::vec3 c, const scene::Bounds& b) {  // the documented order, written again
  uint64_t code = 0;
  for (int axis = 0; axis < 3; ++axis) {
    double t = (double(c[axis]) - b.min[axis]) / (double(b.max[axis]) - b.min[axis]);
    uint64_t q = std::min<uint64_t>(uint64_t(std::clamp(t, 0.0, 1.0) * 2097152.0), 2097151);
    for (int bit = 0; bit < 21; ++bit) code |= ((q >> bit) & 1) << (3 * bit + axis);
  }
  return code;
}

// The documented sort key, written again: facing (2 * dominant axis + positive), then Morton.
inline uint64_t orderKey(const bake::Patch& p, const scene::Bounds& b) {
  const glm::vec3 a = glm::abs(p.normal);
  const int axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
  const uint64_t facing = 2 * axis + (p.normal[axis] > 0 ? 1 : 0);
  return facing << 61 | morton(p.centre, b) >> 2;
}

// Everything that must hold for any patch set of any render mesh.
inline void expectValid(const Scene& render, const PatchSet& ps, float patchSize) {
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

inline Scene cornell() { return scene::loadScene(scene::builtinCornellBoxPath()); }

struct Baked {
  float size = 0;
  Scene render;
  PatchSet patches;
  double refineSeconds = 0, buildSeconds = 0;
};
inline Baked bake(const Scene& source, uint32_t target, uint32_t samples = 8) {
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
inline void addQuad(Scene& s, glm::vec3 o, glm::vec3 u, glm::vec3 v, uint32_t material, bool areaLight = false,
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

inline Scene oneMaterial() {
  Scene s;
  scene::Material m;
  m.baseColorFactor = glm::vec4(0.5f, 0.6f, 0.7f, 1);
  m.meanAlbedo = glm::vec3(0.5f, 0.6f, 0.7f);
  s.materials.push_back(m);
  return s;
}


// A 16 x 16 texture of pseudo-random sRGB texels with a known mean linear colour.
inline scene::Texture testTexture(glm::dvec3* meanLinear, bool halfTransparent = false) {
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


inline Scene scaled(const Scene& s, float k) {
  Scene out = s;
  for (Vertex& v : out.vertices) v.position *= k;
  out.bounds.min *= k, out.bounds.max *= k;
  return out;
}


}  // namespace bounce::bake
