// Patches of a render mesh: triangles grouped by grid cell, connected surface and normal;
// slivers merged into a neighbour (patch_merge.cpp); area, centre, normal, albedo
// (texture-averaged, patch_albedo.cpp) and emission; Morton order; stratified sample points;
// per-vertex interpolation weights (patch_vertex_weights.cpp).
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numeric>

#include "engine/bake/patch_build.h"
#include "engine/bake/patches.h"
#include "engine/error.h"

namespace bounce::bake {

using scene::Scene;
using scene::Vertex;

namespace detail {

Csr buildCsr(size_t rows, std::vector<std::pair<uint32_t, uint32_t>>& pairs) {
  tbb::parallel_sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  Csr c;
  c.offset.assign(rows + 1, 0);
  c.items.resize(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) c.offset[pairs[i].first + 1]++, c.items[i] = pairs[i].second;
  for (size_t r = 0; r < rows; ++r) c.offset[r + 1] += c.offset[r];
  return c;
}

}  // namespace detail

namespace {

using namespace detail;

constexpr double kPi = 3.14159265358979323846;
// A triangle joins a cluster of its cell when its normal is within 20 degrees of the cluster's
// first (largest) triangle, so a patch's triangles are within about 40 degrees of each other.
constexpr float kClusterCos = 0.93969262f;  // cos 20 deg

uint32_t floatKey(float f) { return f == 0.0f ? 0u : std::bit_cast<uint32_t>(f); }

// --- Stage 1: per triangle, primitive, area, centroid, normal ----------------------------------

std::vector<TriangleInfo> measureTriangles(const Scene& scene) {
  const size_t nt = scene.triangleCount();
  std::vector<TriangleInfo> tri(nt);
  for (size_t p = 0; p < scene.primitives.size(); ++p)
    for (uint32_t t = scene.primitives[p].firstIndex / 3;
         t < (scene.primitives[p].firstIndex + scene.primitives[p].indexCount) / 3; ++t)
      tri[t].primitive = uint32_t(p);
  auto vert = [&](size_t t, int k) -> const Vertex& { return scene.vertices[scene.indices[3 * t + k]]; };
  tbb::parallel_for(size_t(0), nt, [&](size_t t) {
    const Vertex &a = vert(t, 0), &b = vert(t, 1), &c = vert(t, 2);
    glm::dvec3 cr = glm::cross(glm::dvec3(b.position) - glm::dvec3(a.position),
                               glm::dvec3(c.position) - glm::dvec3(a.position));
    double len = glm::length(cr);
    TriangleInfo& info = tri[t];
    info.centroid =
        glm::vec3((glm::dvec3(a.position) + glm::dvec3(b.position) + glm::dvec3(c.position)) / 3.0);
    info.area = float(0.5 * len);
    glm::vec3 shading = a.normal + b.normal + c.normal;
    if (len > 0 && std::isfinite(len)) {
      // The winding's normal, turned to the side the shading normals face (what lighting sees).
      info.normal = glm::vec3(cr / len);
      if (glm::dot(info.normal, shading) < 0) info.normal = -info.normal;
    } else {
      float sl = glm::length(shading);
      info.normal = sl > 0 ? shading / sl : glm::vec3(0, 1, 0);
    }
  });
  return tri;
}

// --- Stage 2: connected surfaces, the union of triangles over shared position nodes ------------

// Vertices at bit-identical positions are one node: surfaces that meet at a uv seam, a normal
// crease or a primitive boundary are connected (surfaces that only come close are not).
std::vector<uint32_t> positionNodes(const Scene& s, uint32_t* nodeCount) {
  const size_t n = s.vertices.size();
  std::vector<std::array<uint32_t, 4>> keys(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    const glm::vec3& p = s.vertices[i].position;
    keys[i] = {floatKey(p.x), floatKey(p.y), floatKey(p.z), uint32_t(i)};
  });
  tbb::parallel_sort(keys.begin(), keys.end());
  std::vector<uint32_t> node(n);
  uint32_t count = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0 && !std::equal(keys[i].begin(), keys[i].begin() + 3, keys[i - 1].begin())) ++count;
    node[keys[i][3]] = count;
  }
  *nodeCount = n ? count + 1 : 0;
  return node;
}

// Each triangle's connected surface (component), numbered as met, from mesh.node.
std::vector<uint32_t> connectSurfaces(const PatchMesh& mesh) {
  const Scene& scene = mesh.scene;
  const size_t nt = mesh.triangles();
  UnionFind nodes(mesh.nodeCount);
  for (size_t t = 0; t < nt; ++t) {
    nodes.unite(mesh.node[scene.indices[3 * t]], mesh.node[scene.indices[3 * t + 1]]);
    nodes.unite(mesh.node[scene.indices[3 * t]], mesh.node[scene.indices[3 * t + 2]]);
  }
  std::vector<uint32_t> triComponent(nt);
  std::vector<uint32_t> componentOf(mesh.nodeCount, kNone);  // by root node, numbered as met
  uint32_t next = 0;
  for (size_t t = 0; t < nt; ++t) {
    uint32_t root = nodes.find(mesh.node[scene.indices[3 * t]]);
    if (componentOf[root] == kNone) componentOf[root] = next++;
    triComponent[t] = componentOf[root];
  }
  return triComponent;
}

// --- Stage 3: groups (component, light class, grid cell of the centroid), normal clusters -------

// Each triangle's initial patch: within a group, greedy normal clusters (the largest unassigned
// triangle seeds a cluster of every unassigned triangle within kClusterCos of it).
std::vector<uint32_t> clusterTriangles(const PatchMesh& mesh, uint32_t& initialCount) {
  const size_t nt = mesh.triangles();
  const std::vector<TriangleInfo>& tri = mesh.tri;
  struct GroupKey {
    uint64_t a, b;
    uint32_t t;
    bool operator<(const GroupKey& o) const { return a != o.a ? a < o.a : b != o.b ? b < o.b : t < o.t; }
  };
  std::vector<GroupKey> keys(nt);
  tbb::parallel_for(size_t(0), nt, [&](size_t t) {
    uint64_t cell = 0;
    for (int axis = 0; axis < 3; ++axis) {
      double c = std::floor((double(tri[t].centroid[axis]) - double(mesh.bounds.min[axis])) * mesh.invSize);
      cell = (cell << 21) | uint64_t(std::clamp(c, 0.0, double((1 << 21) - 1)));
    }
    keys[t] = {(uint64_t(mesh.triComponent[t]) << 32) | mesh.lightClass(t), cell, uint32_t(t)};
  });
  tbb::parallel_sort(keys.begin(), keys.end());
  std::vector<uint32_t> groupStart;
  for (size_t i = 0; i < nt; ++i)
    if (i == 0 || keys[i].a != keys[i - 1].a || keys[i].b != keys[i - 1].b) groupStart.push_back(uint32_t(i));
  groupStart.push_back(uint32_t(nt));
  const size_t groups = groupStart.size() - 1;

  std::vector<uint32_t> localCluster(nt);  // by sorted position
  std::vector<uint32_t> groupClusters(groups + 1, 0);
  tbb::parallel_for(size_t(0), groups, [&](size_t g) {
    const uint32_t begin = groupStart[g], end = groupStart[g + 1];
    std::vector<uint32_t> order(end - begin);
    std::iota(order.begin(), order.end(), begin);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) {
      return mesh.areaKey(tri[keys[x].t].area) > mesh.areaKey(tri[keys[y].t].area);
    });
    for (uint32_t i : order) localCluster[i] = kNone;
    uint32_t clusters = 0;
    for (size_t s = 0; s < order.size(); ++s) {
      if (localCluster[order[s]] != kNone) continue;
      const glm::vec3 seed = tri[keys[order[s]].t].normal;
      for (size_t j = s; j < order.size(); ++j)
        if (localCluster[order[j]] == kNone && glm::dot(tri[keys[order[j]].t].normal, seed) >= kClusterCos)
          localCluster[order[j]] = clusters;
      localCluster[order[s]] = clusters++;  // even if its own normal is odd (never unassigned)
    }
    groupClusters[g + 1] = clusters;
  });
  for (size_t g = 0; g < groups; ++g) groupClusters[g + 1] += groupClusters[g];
  initialCount = groupClusters[groups];
  std::vector<uint32_t> initialOf(nt);  // triangle -> initial patch
  for (size_t g = 0; g < groups; ++g)
    for (uint32_t i = groupStart[g]; i < groupStart[g + 1]; ++i)
      initialOf[keys[i].t] = groupClusters[g] + localCluster[i];
  return initialOf;
}

// --- Stage 4: initial patches' sums, triangles and neighbours -----------------------------------

// Sums, triangles and neighbours (patches touching a shared position node) of initial.of's patches.
void sumInitialPatches(const PatchMesh& mesh, InitialPatches& initial) {
  const size_t nt = mesh.triangles();
  const std::vector<TriangleInfo>& tri = mesh.tri;
  initial.sums.resize(initial.count);
  for (size_t t = 0; t < nt; ++t) {
    PatchSums& s = initial.sums[initial.of[t]];
    s.area += tri[t].area;
    s.normal += double(tri[t].area) * glm::dvec3(tri[t].normal);
    s.centre += double(tri[t].area) * glm::dvec3(tri[t].centroid);
    s.component = mesh.triComponent[t], s.lightClass = mesh.lightClass(t);
  }
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  pairs.reserve(3 * nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) pairs.emplace_back(mesh.vertexNode(t, k), initial.of[t]);
  initial.nodePatches = buildCsr(mesh.nodeCount, pairs);
  pairs.clear();
  for (size_t t = 0; t < nt; ++t) pairs.emplace_back(initial.of[t], uint32_t(t));
  initial.triangles = buildCsr(initial.count, pairs);
}

// --- Stage 5: the final patches' attributes, then Morton order ---------------------------------

// One final patch: its triangles (sorted) and attributes from them; firstTriangle is left.
Patch assemblePatch(const PatchMesh& mesh, const std::vector<glm::vec4>& triAlbedo, std::vector<uint32_t>& tris) {
  const std::vector<TriangleInfo>& tri = mesh.tri;
  std::sort(tris.begin(), tris.end());
  double area = 0, covered = 0;
  glm::dvec3 centre(0), normal(0), albedo(0), emission(0);
  std::vector<std::pair<uint32_t, double>> byMaterial;
  uint32_t largest = tris.front();
  for (uint32_t t : tris) {
    const double a = tri[t].area;
    area += a;
    centre += a * glm::dvec3(tri[t].centroid);
    normal += a * glm::dvec3(tri[t].normal);
    covered += a * triAlbedo[t].a;
    albedo += a * triAlbedo[t].a * glm::dvec3(triAlbedo[t]);
    if (!mesh.isLight(t)) emission += a * kPi * glm::dvec3(triangleMaterial(mesh, t).emissive);
    uint32_t mat = tri[t].primitive != kNone ? mesh.scene.primitives[tri[t].primitive].material : 0;
    auto it = std::find_if(byMaterial.begin(), byMaterial.end(), [&](const auto& e) { return e.first == mat; });
    if (it == byMaterial.end())
      byMaterial.emplace_back(mat, a);
    else
      it->second += a;
    if (mesh.areaKey(tri[t].area) > mesh.areaKey(tri[largest].area)) largest = t;
  }
  Patch p;
  p.area = float(area);
  p.centre = glm::vec3(centre / area);
  double nl = glm::length(normal);
  p.normal = nl > 1e-12 * area ? glm::vec3(normal / nl) : tri[largest].normal;
  p.material = std::max_element(byMaterial.begin(), byMaterial.end(), [&](const auto& x, const auto& y) {
                 const int64_t kx = mesh.areaKey(x.second), ky = mesh.areaKey(y.second);
                 return kx < ky || (kx == ky && x.first > y.first);
               })->first;
  p.albedo = covered > 0 ? glm::clamp(glm::vec3(albedo / covered), 0.0f, 1.0f) : glm::vec3(0);
  p.emission = glm::vec3(emission / area);
  p.triangleCount = uint32_t(tris.size());
  return p;
}

// The merged patches, sorted by facing, then Morton order of the centres (ties keep the
// grouping order), with their triangles.
PatchSet sortedPatches(const PatchMesh& mesh, const InitialPatches& initial, const MergedPatches& merged,
                       const std::vector<glm::vec4>& triAlbedo) {
  std::vector<uint32_t> finalRoots;
  for (uint32_t p = 0; p < initial.count; ++p)
    if (merged.merged.parent[p] == p) finalRoots.push_back(p);
  const size_t np = finalRoots.size(), nt = mesh.triangles();
  std::vector<Patch> patches(np);
  std::vector<std::vector<uint32_t>> patchTris(np);
  tbb::parallel_for(size_t(0), np, [&](size_t i) {
    std::vector<uint32_t>& tris = patchTris[i];
    for (uint32_t m : merged.members[finalRoots[i]])
      tris.insert(tris.end(), initial.triangles.begin(m), initial.triangles.end(m));
    patches[i] = assemblePatch(mesh, triAlbedo, tris);
  });

  std::vector<uint64_t> code(np);
  for (size_t i = 0; i < np; ++i) code[i] = patchOrderKey(patches[i], mesh.bounds);
  std::vector<uint32_t> order(np);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return code[x] < code[y]; });

  PatchSet set;
  set.patchSize = mesh.patchSize;
  set.patches.resize(np);
  set.triangles.reserve(nt);
  set.trianglePatch.assign(nt, 0);
  for (size_t i = 0; i < np; ++i) {
    Patch& p = set.patches[i] = patches[order[i]];
    p.firstTriangle = uint32_t(set.triangles.size());
    for (uint32_t t : patchTris[order[i]]) set.triangles.push_back(t), set.trianglePatch[t] = uint32_t(i);
  }
  return set;
}

// --- Stage 6: samples, stratified over the patch's area CDF, uniform within the triangle -----------

void placeSamples(const PatchMesh& mesh, uint32_t spp, PatchSet& set) {
  const std::vector<TriangleInfo>& tri = mesh.tri;
  const size_t np = set.patches.size();
  set.samplesPerPatch = spp;
  set.samples.resize(np * spp);
  tbb::parallel_for(size_t(0), np, [&](size_t i) {
    const Patch& p = set.patches[i];
    const TriangleIndex* tris = &set.triangles[p.firstTriangle];
    double cumulative = 0;
    uint32_t at = 0;
    uint64_t h = mix64(0x243f6a8885a308d3ull ^ (uint64_t(i) << 8) ^ tris[0]);
    for (uint32_t k = 0; k < spp; ++k) {
      h = mix64(h);
      const double u = (k + unitFloat(h)) / spp * double(p.area);
      while (at + 1 < p.triangleCount && cumulative + tri[tris[at]].area <= u)
        cumulative += tri[tris[at]].area, ++at;
      const size_t t = tris[at];
      const double a = tri[t].area;
      // The stratified coordinate, rescaled into this triangle, and a fresh one.
      float su = a > 0 ? float(std::clamp((u - cumulative) / a, 0.0, 1.0)) : 0.5f;
      float sv = unitFloat(mix64(h ^ 0x9e3779b97f4a7c15ull));
      float r = std::sqrt(su);
      float w0 = 1 - r, w1 = r * (1 - sv), w2 = r * sv;
      const Vertex &v0 = mesh.vertex(t, 0), &v1 = mesh.vertex(t, 1), &v2 = mesh.vertex(t, 2);
      PatchSample& s = set.samples[i * spp + k];
      s.position = w0 * v0.position + w1 * v1.position + w2 * v2.position;
      glm::vec3 n = w0 * v0.normal + w1 * v1.normal + w2 * v2.normal;
      float nl = glm::length(n);
      s.normal = nl > 1e-20f ? n / nl : p.normal;
      if (glm::dot(s.normal, p.normal) < 0) s.normal = -s.normal;
    }
  });
}

void checkArguments(const Scene& scene, float patchSize, const PatchOptions& options, const std::string& label) {
  if (!(patchSize > 0) || !std::isfinite(patchSize))
    throw Error("buildPatches: patch size " + std::to_string(patchSize) + ": expected a finite number > 0");
  if (options.samplesPerPatch < 1 || options.samplesPerPatch > 64)
    throw Error("buildPatches: samples per patch " + std::to_string(options.samplesPerPatch) +
                ": expected 1..64");
  detail::validateMesh(scene, "buildPatches");
  const size_t nt = scene.triangleCount();
  if (nt == 0) throw Error(label + ": buildPatches: the scene has no triangles");
  if (nt >= kNone) throw Error(label + ": buildPatches: too many triangles");
}

}  // namespace

scene::Bounds meshBounds(const Scene& scene) {
  scene::Bounds b;
  for (const Vertex& v : scene.vertices) b.extend(v.position);
  return b;
}

uint64_t patchMortonCode(const glm::vec3& centre, const scene::Bounds& bounds) {
  if (bounds.empty()) return 0;
  uint64_t code = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const double size = double(bounds.max[axis]) - double(bounds.min[axis]);
    double t = size > 0 ? (double(centre[axis]) - double(bounds.min[axis])) / size : 0.0;
    t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
    uint64_t q = std::min<uint64_t>(uint64_t(t * double(1 << 21)), (1 << 21) - 1);
    for (int bit = 0; bit < 21; ++bit) code |= ((q >> bit) & 1) << (3 * bit + axis);
  }
  return code;
}

uint32_t patchFacing(const glm::vec3& n) {
  const glm::vec3 a = glm::abs(n);
  const int axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
  return uint32_t(2 * axis + (n[axis] > 0 ? 1 : 0));
}

uint64_t patchOrderKey(const Patch& patch, const scene::Bounds& bounds) {
  return uint64_t(patchFacing(patch.normal)) << 61 | patchMortonCode(patch.centre, bounds) >> 2;
}


PatchSet buildPatches(const Scene& scene, float patchSize, const PatchOptions& options,
                      const Progress& progress) {
  const std::string label = detail::sceneLabel(scene);
  checkArguments(scene, patchSize, options, label);
  progress("patches", 0.0);

  const double invSize = 1.0 / double(patchSize);
  PatchMesh mesh{scene, patchSize, invSize, AreaKey{invSize * invSize}, meshBounds(scene), measureTriangles(scene)};
  double totalArea = 0;
  for (const TriangleInfo& t : mesh.tri) totalArea += t.area;
  if (!(totalArea > 0) || !std::isfinite(totalArea))
    throw Error(label + ": buildPatches: the scene has no triangle area to cut into patches");
  progress.throwIfCancelled();

  mesh.node = positionNodes(scene, &mesh.nodeCount);
  mesh.triComponent = connectSurfaces(mesh);
  progress("patches", 0.1);

  InitialPatches initial;
  initial.of = clusterTriangles(mesh, initial.count);
  progress("patches", 0.25);
  progress.throwIfCancelled();
  sumInitialPatches(mesh, initial);
  const MergedPatches merged = mergePatches(mesh, initial);
  progress("patches", 0.4);
  progress.throwIfCancelled();

  const std::vector<glm::vec4> triAlbedo = triangleAlbedo(mesh);
  progress.throwIfCancelled();
  PatchSet set = sortedPatches(mesh, initial, merged, triAlbedo);
  progress("patches", 0.6);
  progress.throwIfCancelled();

  placeSamples(mesh, options.samplesPerPatch, set);
  progress("patches", 0.7);
  progress.throwIfCancelled();

  computeVertexWeights(mesh, set);
  progress("patches", 1.0);
  progress.throwIfCancelled();
  return set;
}

}  // namespace bounce::bake
