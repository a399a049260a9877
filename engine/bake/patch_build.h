#pragma once
// What the stages of buildPatches() share (private to engine/bake): the scene's triangles and
// surfaces as every stage reads them, the initial patches the merging works on, compressed rows,
// a union-find, the area keys that keep decisions scale invariant, and a stateless hash.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/patches.h"

namespace bounce::bake::detail {

constexpr uint32_t kNone = UINT32_MAX;

inline uint64_t mix64(uint64_t x) {  // splitmix64 finaliser: a stateless hash for stratification jitter
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
inline float unitFloat(uint64_t h) { return float(h >> 40) * (1.0f / 16777216.0f); }  // [0, 1)

struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Compressed rows: row r is items[offset[r] .. offset[r + 1]).
struct Csr {
  std::vector<uint32_t> offset, items;
  const uint32_t* begin(size_t r) const { return items.data() + offset[r]; }
  const uint32_t* end(size_t r) const { return items.data() + offset[r + 1]; }
  size_t size(size_t r) const { return offset[r + 1] - offset[r]; }
};
// Rows from (row, item) pairs, sorted and unique per row (pairs are sorted in place).
Csr buildCsr(size_t rows, std::vector<std::pair<uint32_t, uint32_t>>& pairs);

// Orders and ties decided on areas and weights quantised relative to the patch size, so that
// the same scene at another scale (rounded differently) makes the same decisions.
struct AreaKey {
  double invArea;  // 1 / patchSize^2
  int64_t operator()(double area) const { return int64_t(std::llround(std::min(area * invArea, 1e12) * 65536.0)); }
};

struct TriangleInfo {
  glm::vec3 centroid{0};
  float area = 0;
  glm::vec3 normal{0, 1, 0};
  uint32_t primitive = kNone;
};

// The render mesh as the stages see it: per triangle its primitive, area, centroid and normal;
// vertices at bit-identical positions as one node; triangles connected through nodes as one
// surface (component).
struct PatchMesh {
  const scene::Scene& scene;
  float patchSize;
  double invSize;  // 1 / patchSize
  AreaKey areaKey;
  scene::Bounds bounds;  // meshBounds()
  std::vector<TriangleInfo> tri;
  std::vector<uint32_t> node;  // per vertex
  uint32_t nodeCount = 0;
  std::vector<uint32_t> triComponent;

  size_t triangles() const { return tri.size(); }
  const scene::Vertex& vertex(size_t t, int k) const { return scene.vertices[scene.indices[3 * t + k]]; }
  uint32_t vertexNode(size_t t, int k) const { return node[scene.indices[3 * t + k]]; }
  bool isLight(size_t t) const { return tri[t].primitive != kNone && scene.primitives[tri[t].primitive].areaLight; }
  // Area-light primitives form patches of their own: a group class per light primitive.
  uint32_t lightClass(size_t t) const { return isLight(t) ? tri[t].primitive + 1 : 0u; }
};

// An initial patch's area-weighted sums (merging adds them up).
struct PatchSums {
  double area = 0;
  glm::dvec3 normal{0}, centre{0};  // area-weighted sums
  uint32_t component = 0, lightClass = 0;
};

// The clusters of triangles the grouping makes, before slivers merge.
struct InitialPatches {
  uint32_t count = 0;
  std::vector<uint32_t> of;  // triangle -> initial patch
  std::vector<PatchSums> sums;
  Csr nodePatches;           // position node -> the initial patches touching it
  Csr triangles;             // initial patch -> its triangles
};

// The merging's result: each initial patch's root (a final patch) and each root's members.
struct MergedPatches {
  UnionFind merged;
  std::vector<std::vector<uint32_t>> members;
};

// Slivers into their most similar neighbours, clutter into one patch per cell, zero-area
// leftovers into the nearest patch (patch_merge.cpp). Adds up `initial.sums`.
MergedPatches mergePatches(const PatchMesh& mesh, InitialPatches& initial);

// Per triangle: the albedo (base colour x texture averaged over the triangle) and coverage
// (alpha, for materials that are not opaque - as Material::meanAlbedo weights texels), as
// rgb, coverage (patch_albedo.cpp).
std::vector<glm::vec4> triangleAlbedo(const PatchMesh& mesh);
// The material of triangle t (the first material, or a default one, outside any primitive).
const scene::Material& triangleMaterial(const PatchMesh& mesh, size_t t);

// The vertex weights of every render vertex (patch_vertex_weights.cpp); `set` holds the sorted
// patches with their triangles.
void computeVertexWeights(const PatchMesh& mesh, PatchSet& set);

}  // namespace bounce::bake::detail
