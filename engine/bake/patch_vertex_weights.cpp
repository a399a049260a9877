// buildPatches()' vertex weights (patch_build.h, patches.h): per render vertex, up to 4 nearby
// patches that face like it, reached from its own patches through neighbours that qualify.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>

#include "engine/bake/patch_build.h"

namespace bounce::bake::detail {
namespace {

// Patches whose centre is within kRadius * patchSize, facing within 60 degrees of the vertex
// normal, reached from the vertex's own patches through neighbours that qualify.
constexpr float kRadius = 1.5f;
constexpr float kWeightCos = 0.5f;
constexpr size_t kMaxVisited = 256;  // bounds the search per vertex on pathological meshes

// What the search of every vertex reads.
struct PatchGraph {
  Csr patchNeighbours;    // final patches sharing a position node
  Csr vertexPatches;      // the patches of a vertex's own triangles
  std::vector<bool> patchLight;
};

PatchGraph patchGraph(const PatchMesh& mesh, const PatchSet& set) {
  const size_t nt = mesh.triangles(), nv = mesh.scene.vertices.size(), np = set.patches.size();
  const std::vector<uint32_t>& indices = mesh.scene.indices;
  PatchGraph g;
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  pairs.reserve(3 * nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) pairs.emplace_back(mesh.vertexNode(t, k), set.trianglePatch[t]);
  const Csr nodeFinal = buildCsr(mesh.nodeCount, pairs);
  pairs.clear();
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t nd = mesh.vertexNode(t, k);
      for (const uint32_t* q = nodeFinal.begin(nd); q != nodeFinal.end(nd); ++q)
        if (*q != set.trianglePatch[t]) pairs.emplace_back(set.trianglePatch[t], *q);
    }
  g.patchNeighbours = buildCsr(np, pairs);
  pairs.clear();
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) pairs.emplace_back(indices[3 * t + k], set.trianglePatch[t]);
  g.vertexPatches = buildCsr(nv, pairs);
  g.patchLight.resize(np);
  for (size_t i = 0; i < np; ++i) g.patchLight[i] = mesh.isLight(set.triangles[set.patches[i].firstTriangle]);
  return g;
}

// One thread's search state.
struct Search {
  std::vector<uint32_t> visited, queue;
  std::vector<std::pair<float, uint32_t>> candidates;
};

// Vertex v's weights: its own patches and those the search reaches through qualifying
// neighbours, weighted area * (1 - d / radius)^2 (own patches at least area / 100), the 4
// largest normalised; without any, the own patch that faces the vertex normal best.
VertexPatchWeights weightsOf(const PatchMesh& mesh, const PatchSet& set, const PatchGraph& g, size_t v, Search& s) {
  VertexPatchWeights out;
  const Csr& vertexPatches = g.vertexPatches;
  if (vertexPatches.size(v) == 0) {  // not drawn: any valid entry
    out.patch[0] = 0, out.weight[0] = 1;
    return out;
  }
  const float radius = kRadius * mesh.patchSize;
  const scene::Vertex& vx = mesh.scene.vertices[v];
  glm::vec3 n = vx.normal;
  float nl = glm::length(n);
  n = nl > 1e-20f ? n / nl : set.patches[*vertexPatches.begin(v)].normal;
  bool allowLight = false, allowOther = false;
  s.visited.clear(), s.queue.clear(), s.candidates.clear();
  auto consider = [&](uint32_t q, bool own) {
    const Patch& p = set.patches[q];
    if (glm::dot(p.normal, n) <= kWeightCos) return false;
    float d = glm::length(p.centre - vx.position);
    float f = std::max(0.0f, 1.0f - d / radius);
    // A vertex's own patches always count a little (their centre may be far on big patches).
    float w = p.area * std::max(f * f, own ? 1e-2f : 0.0f);
    if (!(w > 0)) return false;
    s.candidates.emplace_back(w, q);
    return true;
  };
  for (const uint32_t* q = vertexPatches.begin(v); q != vertexPatches.end(v); ++q) {
    (g.patchLight[*q] ? allowLight : allowOther) = true;
    s.visited.push_back(*q), s.queue.push_back(*q);
    consider(*q, true);
  }
  for (size_t head = 0; head < s.queue.size() && s.visited.size() < kMaxVisited; ++head) {
    const uint32_t from = s.queue[head];
    for (const uint32_t* q = g.patchNeighbours.begin(from); q != g.patchNeighbours.end(from); ++q) {
      if (std::find(s.visited.begin(), s.visited.end(), *q) != s.visited.end()) continue;
      s.visited.push_back(*q);
      if (!(g.patchLight[*q] ? allowLight : allowOther)) continue;
      if (consider(*q, false)) s.queue.push_back(*q);  // spread only through qualifying patches
    }
  }
  std::vector<std::pair<float, uint32_t>>& candidates = s.candidates;
  if (candidates.empty()) {  // e.g. shading normal far from every patch: its best own patch
    uint32_t best = *vertexPatches.begin(v);
    for (const uint32_t* q = vertexPatches.begin(v); q != vertexPatches.end(v); ++q)
      if (glm::dot(set.patches[*q].normal, n) > glm::dot(set.patches[best].normal, n)) best = *q;
    out.patch[0] = best, out.weight[0] = 1;
    return out;
  }
  const size_t keep = std::min<size_t>(4, candidates.size());
  std::partial_sort(candidates.begin(), candidates.begin() + keep, candidates.end(), [&](const auto& x, const auto& y) {
    const int64_t kx = mesh.areaKey(x.first), ky = mesh.areaKey(y.first);
    return kx > ky || (kx == ky && x.second < y.second);
  });
  double total = 0;
  for (size_t k = 0; k < keep; ++k) total += candidates[k].first;
  for (size_t k = 0; k < keep; ++k)
    out.patch[k] = candidates[k].second, out.weight[k] = float(candidates[k].first / total);
  return out;
}

}  // namespace

void computeVertexWeights(const PatchMesh& mesh, PatchSet& set) {
  const PatchGraph g = patchGraph(mesh, set);
  const size_t nv = mesh.scene.vertices.size();
  set.vertexWeights.resize(nv);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 1024), [&](const tbb::blocked_range<size_t>& range) {
    Search search;
    for (size_t v = range.begin(); v != range.end(); ++v) set.vertexWeights[v] = weightsOf(mesh, set, g, v, search);
  });
}

}  // namespace bounce::bake::detail
