// buildPatches()' merging of initial patches (patch_build.h): slivers into their most similar
// neighbour, clutter into one patch per grid cell, zero-area leftovers into the nearest patch.
#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>

#include "engine/bake/patch_build.h"

namespace bounce::bake::detail {
namespace {

// A sliver (area below kSliver * patchSize^2: a partial cell at an edge, a small part) merges
// into a neighbouring patch within 35 degrees, failing that within 60, failing that 85.
constexpr double kMergeDots[] = {0.81915204, 0.5, 0.08715574};
constexpr float kSliver = 0.5f;
constexpr double kClutterDot = 0.5;  // see mergeClutter()
constexpr double kDotTie = 1e-6;     // normal dot products closer than this are a tie

glm::dvec3 unitNormal(const glm::dvec3& n) {
  double l = glm::length(n);
  return l > 0 ? n / l : glm::dvec3(0);
}

class Merging {
 public:
  Merging(const PatchMesh& mesh, InitialPatches& initial)
      : mesh_(mesh),
        initial_(initial),
        sums_(initial.sums),
        sliverArea_(double(kSliver) * double(mesh.patchSize) * double(mesh.patchSize)),
        result_{UnionFind(initial.count), std::vector<std::vector<uint32_t>>(initial.count)} {
    for (uint32_t p = 0; p < initial.count; ++p) result_.members[p] = {p};
  }

  MergedPatches run() {
    // First into similar surfaces only; what is left (small curved or folded pieces, a few
    // per cent of the area) joins less similar neighbours, but never one facing away (the two
    // sides of a thin wall or leaf stay apart).
    for (double minDot : kMergeDots) mergeSlivers(minDot);
    mergeClutter();
    mergeZeroArea();
    return std::move(result_);
  }

 private:
  bool isRoot(uint32_t p) const { return result_.merged.parent[p] == p; }

  // The initial patches touching initial patch p through shared position nodes (repeats and all).
  void neighboursOf(uint32_t p, std::vector<uint32_t>& out) const {
    const Csr& triangles = initial_.triangles;
    const Csr& nodePatches = initial_.nodePatches;
    for (const uint32_t* t = triangles.begin(p); t != triangles.end(p); ++t)
      for (int k = 0; k < 3; ++k) {
        uint32_t nd = mesh_.vertexNode(*t, k);
        for (const uint32_t* q = nodePatches.begin(nd); q != nodePatches.end(nd); ++q)
          if (*q != p) out.push_back(*q);
      }
  }

  void mergeInto(uint32_t p, uint32_t into) {
    std::vector<std::vector<uint32_t>>& members = result_.members;
    result_.merged.parent[p] = into;
    sums_[into].area += sums_[p].area;
    sums_[into].normal += sums_[p].normal;
    sums_[into].centre += sums_[p].centre;
    members[into].insert(members[into].end(), members[p].begin(), members[p].end());
    members[p] = {};
  }

  // The neighbour of sliver p's surface (and light class) with the closest normal, within minDot
  // (any, for a zero-area p); ties to the smaller patch, then the lower index. kNone if none.
  uint32_t closestNeighbour(uint32_t p, double minDot) {
    around_.clear();
    for (uint32_t m : result_.members[p]) neighboursOf(m, around_);
    const double area = sums_[p].area;
    const glm::dvec3 np = unitNormal(sums_[p].normal);
    uint32_t best = kNone;
    double bestDot = -2;
    for (uint32_t q0 : around_) {
      uint32_t q = result_.merged.find(q0);
      if (q == p || sums_[q].component != sums_[p].component || sums_[q].lightClass != sums_[p].lightClass) continue;
      double d = glm::dot(np, unitNormal(sums_[q].normal));
      if (area > 0 && d < minDot) continue;  // zero-area patches join any neighbour
      if (best == kNone || d > bestDot + kDotTie) {
        best = q, bestDot = d;
      } else if (d > bestDot - kDotTie) {
        const int64_t qa = mesh_.areaKey(sums_[q].area), ba = mesh_.areaKey(sums_[best].area);
        if (qa < ba || (qa == ba && q < best)) best = q, bestDot = std::max(bestDot, d);
      }
    }
    return best;
  }

  // Smallest first, each sliver into the neighbour of its surface with the closest normal,
  // within minDot; repeated while the result is still a sliver.
  void mergeSlivers(double minDot) {
    using Item = std::pair<int64_t, uint32_t>;  // area key, patch
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    for (uint32_t p = 0; p < initial_.count; ++p)
      if (isRoot(p) && sums_[p].area < sliverArea_) heap.emplace(mesh_.areaKey(sums_[p].area), p);
    while (!heap.empty()) {
      auto [key, p] = heap.top();
      heap.pop();
      const double area = sums_[p].area;
      if (!isRoot(p) || mesh_.areaKey(area) != key || area >= sliverArea_) continue;
      const uint32_t best = closestNeighbour(p, minDot);
      if (best == kNone) continue;
      mergeInto(p, best);
      if (sums_[best].area < sliverArea_) heap.emplace(mesh_.areaKey(sums_[best].area), best);
    }
  }

  // Clutter: separate objects smaller than a sliver (leaves, chain links, small parts) would
  // each stay a patch or several; the slivers of such objects that lie in one grid cell and
  // face within 60 degrees of each other share one patch. They share no vertices, so vertex
  // weights still never blend them with anything else.
  void mergeClutter() {
    const size_t nt = mesh_.triangles();
    const std::vector<uint32_t>& triComponent = mesh_.triComponent;
    std::vector<double> componentArea(nt ? *std::max_element(triComponent.begin(), triComponent.end()) + 1 : 0, 0.0);
    for (size_t t = 0; t < nt; ++t) componentArea[triComponent[t]] += mesh_.tri[t].area;
    struct Clutter {
      uint64_t cell;
      int64_t area;
      uint32_t patch;
    };
    std::vector<Clutter> clutter;
    for (uint32_t p = 0; p < initial_.count; ++p) {
      if (!isRoot(p) || !(sums_[p].area > 0) || sums_[p].area >= sliverArea_ || sums_[p].lightClass != 0 ||
          componentArea[sums_[p].component] >= sliverArea_)
        continue;
      glm::dvec3 c = sums_[p].centre / sums_[p].area;
      uint64_t cell = 0;
      for (int axis = 0; axis < 3; ++axis)
        cell = (cell << 21) |
               uint64_t(std::clamp(std::floor((c[axis] - double(mesh_.bounds.min[axis])) * mesh_.invSize), 0.0,
                                   double((1 << 21) - 1)));
      clutter.push_back({cell, mesh_.areaKey(sums_[p].area), p});
    }
    std::sort(clutter.begin(), clutter.end(), [](const Clutter& x, const Clutter& y) {
      return x.cell != y.cell ? x.cell < y.cell : x.area != y.area ? x.area > y.area : x.patch < y.patch;
    });
    for (size_t begin = 0, end; begin < clutter.size(); begin = end) {
      for (end = begin; end < clutter.size() && clutter[end].cell == clutter[begin].cell;) ++end;
      for (size_t s = begin; s < end; ++s) {  // largest unmerged first, as the normal clusters
        const uint32_t seed = clutter[s].patch;
        if (!isRoot(seed)) continue;
        const glm::dvec3 n = unitNormal(sums_[seed].normal);
        for (size_t j = s + 1; j < end; ++j) {
          const uint32_t q = clutter[j].patch;
          if (isRoot(q) && glm::dot(n, unitNormal(sums_[q].normal)) >= kClutterDot) mergeInto(q, seed);
        }
      }
    }
  }

  // Zero-area leftovers without any neighbour: into the nearest patch with area.
  void mergeZeroArea() {
    const std::vector<TriangleInfo>& tri = mesh_.tri;
    std::vector<std::vector<uint32_t>>& members = result_.members;
    std::vector<uint32_t> roots;
    for (uint32_t p = 0; p < initial_.count; ++p)
      if (isRoot(p) && sums_[p].area > 0) roots.push_back(p);
    for (uint32_t p = 0; p < initial_.count; ++p) {
      if (!isRoot(p) || sums_[p].area > 0) continue;
      glm::vec3 c = tri[*initial_.triangles.begin(p)].centroid;
      uint32_t best = roots.front();
      float bestD = INFINITY;
      for (uint32_t r : roots) {
        float d = glm::length(tri[*initial_.triangles.begin(r)].centroid - c);
        if (d < bestD) bestD = d, best = r;
      }
      result_.merged.parent[p] = best;
      members[best].insert(members[best].end(), members[p].begin(), members[p].end());
      members[p] = {};
    }
  }

  const PatchMesh& mesh_;
  const InitialPatches& initial_;
  std::vector<PatchSums>& sums_;
  const double sliverArea_;
  MergedPatches result_;
  std::vector<uint32_t> around_;
};

}  // namespace

MergedPatches mergePatches(const PatchMesh& mesh, InitialPatches& initial) { return Merging(mesh, initial).run(); }

}  // namespace bounce::bake::detail
