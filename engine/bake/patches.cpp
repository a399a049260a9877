// Patches of a render mesh: triangles grouped by grid cell, connected surface and normal;
// slivers merged into a neighbour; area, centre, normal, albedo (texture-averaged) and emission;
// Morton order; stratified sample points; per-vertex interpolation weights.
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numeric>
#include <queue>

#include "engine/bake/patches.h"
#include "engine/error.h"

namespace bounce::bake {

using scene::Scene;
using scene::Vertex;

namespace {

constexpr double kPi = 3.14159265358979323846;
// A triangle joins a cluster of its cell when its normal is within 20 degrees of the cluster's
// first (largest) triangle, so a patch's triangles are within about 40 degrees of each other.
constexpr float kClusterCos = 0.93969262f;  // cos 20 deg
// A sliver (area below kSliver * patchSize^2: a partial cell at an edge, a small part) merges
// into a neighbouring patch within 35 degrees, failing that within 60, failing that 85.
constexpr double kMergeDots[] = {0.81915204, 0.5, 0.08715574};
constexpr float kSliver = 0.5f;
constexpr double kClutterDot = 0.5;  // see "Clutter" below
// Vertex weights: patches whose centre is within kRadius * patchSize, facing within 60 degrees
// of the vertex normal, reached from the vertex's own patches through neighbours that qualify.
constexpr float kRadius = 1.5f;
constexpr float kWeightCos = 0.5f;
constexpr size_t kMaxVisited = 256;  // bounds the search per vertex on pathological meshes
// Texture averaging: about this many stratified samples per texel a triangle covers, within
// [kMinSide^2, kMaxSide^2] samples per triangle; a triangle covering more texels than that is
// sampled in a coarser level of a box-filtered mip pyramid.
constexpr double kSamplesPerTexel = 4.0;
constexpr int kMinSide = 2, kMaxSide = 8;

constexpr uint32_t kNone = UINT32_MAX;
constexpr double kDotTie = 1e-6;  // normal dot products closer than this are a tie

uint64_t mix64(uint64_t x) {  // splitmix64 finaliser: a stateless hash for stratification jitter
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
float unitFloat(uint64_t h) { return float(h >> 40) * (1.0f / 16777216.0f); }  // [0, 1)

uint32_t floatKey(float f) { return f == 0.0f ? 0u : std::bit_cast<uint32_t>(f); }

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

// Rows from (row, item) pairs, sorted and unique per row.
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

// sRGB-encoded 8-bit to linear (IEC 61966-2-1).
struct SrgbTable {
  float v[256];
  SrgbTable() {
    for (int i = 0; i < 256; ++i) {
      double c = i / 255.0;
      v[i] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
  }
};

// A base-colour texture in linear colour for averaging: level 0 is the sRGB RGBA8 texture,
// levels 1.. are box-filtered float (rgb, weight) with rgb premultiplied by the weight, the
// weight being alpha when texels count by coverage and 1 otherwise. Repeat wrapping (glTF's
// default sampler).
struct TexturePyramid {
  const scene::Texture* base = nullptr;
  bool alphaWeighted = false;
  struct Level {
    uint32_t width = 0, height = 0;
    std::vector<glm::vec4> texels;
  };
  std::vector<Level> levels;  // levels[0] is mip level 1

  int maxLevel() const {  // the 1 x 1 level
    int l = 0;
    for (uint32_t w = base->width, h = base->height; w > 1 || h > 1; w = (w + 1) / 2, h = (h + 1) / 2) ++l;
    return l;
  }
  glm::vec4 baseTexel(uint32_t x, uint32_t y, const SrgbTable& lut) const {
    const uint8_t* p = &base->rgba8[(size_t(y) * base->width + x) * 4];
    const float w = alphaWeighted ? p[3] / 255.0f : 1.0f;
    return glm::vec4(w * lut.v[p[0]], w * lut.v[p[1]], w * lut.v[p[2]], w);
  }
  void build(int upTo, const SrgbTable& lut) {
    uint32_t w = base->width, h = base->height;
    for (int l = 1; l <= upTo; ++l) {
      Level next;
      next.width = (w + 1) / 2, next.height = (h + 1) / 2;
      next.texels.resize(size_t(next.width) * next.height);
      const Level* prev = l == 1 ? nullptr : &levels.back();
      tbb::parallel_for(uint32_t(0), next.height, [&](uint32_t y) {
        for (uint32_t x = 0; x < next.width; ++x) {
          glm::vec4 sum(0);
          for (uint32_t dy = 0; dy < 2; ++dy)
            for (uint32_t dx = 0; dx < 2; ++dx) {
              uint32_t sx = (2 * x + dx) % w, sy = (2 * y + dy) % h;
              sum += prev ? prev->texels[size_t(sy) * w + sx] : baseTexel(sx, sy, lut);
            }
          next.texels[size_t(y) * next.width + x] = 0.25f * sum;
        }
      });
      levels.push_back(std::move(next));
      w = levels.back().width, h = levels.back().height;
    }
  }
  // Bilinear lookup in `level` (built by build()); returns (premultiplied rgb, weight).
  glm::vec4 sample(int level, glm::vec2 uv, const SrgbTable& lut) const {
    const uint32_t w = level ? levels[size_t(level - 1)].width : base->width;
    const uint32_t h = level ? levels[size_t(level - 1)].height : base->height;
    const double x = double(uv.x) * w - 0.5, y = double(uv.y) * h - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const float ax = float(x - fx), ay = float(y - fy);
    auto wrap = [](double i, uint32_t n) {
      return uint32_t(int64_t(i - double(n) * std::floor(i / double(n)))) % n;
    };
    const uint32_t x0 = wrap(fx, w), x1 = (x0 + 1) % w, y0 = wrap(fy, h), y1 = (y0 + 1) % h;
    auto texel = [&](uint32_t tx, uint32_t ty) {
      return level ? levels[size_t(level - 1)].texels[size_t(ty) * w + tx] : baseTexel(tx, ty, lut);
    };
    return (1 - ay) * ((1 - ax) * texel(x0, y0) + ax * texel(x1, y0)) +
           ay * ((1 - ax) * texel(x0, y1) + ax * texel(x1, y1));
  }
};

struct TriangleInfo {
  glm::vec3 centroid{0};
  float area = 0;
  glm::vec3 normal{0, 1, 0};
  uint32_t primitive = kNone;
};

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
  if (!(patchSize > 0) || !std::isfinite(patchSize))
    throw Error("buildPatches: patch size " + std::to_string(patchSize) + ": expected a finite number > 0");
  if (options.samplesPerPatch < 1 || options.samplesPerPatch > 64)
    throw Error("buildPatches: samples per patch " + std::to_string(options.samplesPerPatch) +
                ": expected 1..64");
  detail::validateMesh(scene, "buildPatches");
  const size_t nt = scene.triangleCount(), nv = scene.vertices.size();
  if (nt == 0) throw Error(label + ": buildPatches: the scene has no triangles");
  if (nt >= kNone) throw Error(label + ": buildPatches: too many triangles");
  progress("patches", 0.0);

  // --- Per triangle: primitive, area, centroid, normal. -------------------------------------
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
  double totalArea = 0;
  for (const TriangleInfo& t : tri) totalArea += t.area;
  if (!(totalArea > 0) || !std::isfinite(totalArea))
    throw Error(label + ": buildPatches: the scene has no triangle area to cut into patches");
  auto isLight = [&](size_t t) {
    return tri[t].primitive != kNone && scene.primitives[tri[t].primitive].areaLight;
  };
  // Area-light primitives form patches of their own: a group class per light primitive.
  auto lightClass = [&](size_t t) { return isLight(t) ? tri[t].primitive + 1 : 0u; };
  progress.throwIfCancelled();

  // --- Connected surfaces: union of triangles over shared position nodes. --------------------
  uint32_t nodeCount = 0;
  const std::vector<uint32_t> node = positionNodes(scene, &nodeCount);
  UnionFind nodes(nodeCount);
  for (size_t t = 0; t < nt; ++t) {
    nodes.unite(node[scene.indices[3 * t]], node[scene.indices[3 * t + 1]]);
    nodes.unite(node[scene.indices[3 * t]], node[scene.indices[3 * t + 2]]);
  }
  std::vector<uint32_t> triComponent(nt);
  {
    std::vector<uint32_t> componentOf(nodeCount, kNone);  // by root node, numbered as met
    uint32_t next = 0;
    for (size_t t = 0; t < nt; ++t) {
      uint32_t root = nodes.find(node[scene.indices[3 * t]]);
      if (componentOf[root] == kNone) componentOf[root] = next++;
      triComponent[t] = componentOf[root];
    }
  }
  progress("patches", 0.1);

  // --- Groups: (component, light class, grid cell of the centroid). ---------------------------
  const scene::Bounds bounds = meshBounds(scene);
  struct GroupKey {
    uint64_t a, b;
    uint32_t t;
    bool operator<(const GroupKey& o) const { return a != o.a ? a < o.a : b != o.b ? b < o.b : t < o.t; }
  };
  std::vector<GroupKey> keys(nt);
  const double invSize = 1.0 / double(patchSize);
  // Orders and ties decided on areas and weights quantised relative to the patch size, so
  // that the same scene at another scale (rounded differently) makes the same decisions.
  const double invArea = invSize * invSize;
  auto areaKey = [&](double area) { return int64_t(std::llround(std::min(area * invArea, 1e12) * 65536.0)); };
  tbb::parallel_for(size_t(0), nt, [&](size_t t) {
    uint64_t cell = 0;
    for (int axis = 0; axis < 3; ++axis) {
      double c = std::floor((double(tri[t].centroid[axis]) - double(bounds.min[axis])) * invSize);
      cell = (cell << 21) | uint64_t(std::clamp(c, 0.0, double((1 << 21) - 1)));
    }
    keys[t] = {(uint64_t(triComponent[t]) << 32) | lightClass(t), cell, uint32_t(t)};
  });
  tbb::parallel_sort(keys.begin(), keys.end());
  std::vector<uint32_t> groupStart;
  for (size_t i = 0; i < nt; ++i)
    if (i == 0 || keys[i].a != keys[i - 1].a || keys[i].b != keys[i - 1].b) groupStart.push_back(uint32_t(i));
  groupStart.push_back(uint32_t(nt));
  const size_t groups = groupStart.size() - 1;

  // Within a group, greedy normal clusters: the largest unassigned triangle seeds a cluster of
  // every unassigned triangle within kClusterCos of it.
  std::vector<uint32_t> localCluster(nt);  // by sorted position
  std::vector<uint32_t> groupClusters(groups + 1, 0);
  tbb::parallel_for(size_t(0), groups, [&](size_t g) {
    const uint32_t begin = groupStart[g], end = groupStart[g + 1];
    std::vector<uint32_t> order(end - begin);
    std::iota(order.begin(), order.end(), begin);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) {
      return areaKey(tri[keys[x].t].area) > areaKey(tri[keys[y].t].area);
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
  const uint32_t initialCount = groupClusters[groups];
  std::vector<uint32_t> initialOf(nt);  // triangle -> initial patch
  for (size_t g = 0; g < groups; ++g)
    for (uint32_t i = groupStart[g]; i < groupStart[g + 1]; ++i)
      initialOf[keys[i].t] = groupClusters[g] + localCluster[i];
  keys = {};
  progress("patches", 0.25);
  progress.throwIfCancelled();

  // Initial patches: sums, members, neighbours (patches touching a shared position node).
  struct Sums {
    double area = 0;
    glm::dvec3 normal{0}, centre{0};  // area-weighted sums
    uint32_t component = 0, lightClass = 0;
  };
  std::vector<Sums> sums(initialCount);
  for (size_t t = 0; t < nt; ++t) {
    Sums& s = sums[initialOf[t]];
    s.area += tri[t].area;
    s.normal += double(tri[t].area) * glm::dvec3(tri[t].normal);
    s.centre += double(tri[t].area) * glm::dvec3(tri[t].centroid);
    s.component = triComponent[t], s.lightClass = lightClass(t);
  }
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  pairs.reserve(3 * nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) pairs.emplace_back(node[scene.indices[3 * t + k]], initialOf[t]);
  const Csr nodePatches = buildCsr(nodeCount, pairs);
  pairs.clear();
  for (size_t t = 0; t < nt; ++t) pairs.emplace_back(initialOf[t], uint32_t(t));
  const Csr initialTriangles = buildCsr(initialCount, pairs);
  pairs.clear();
  pairs.shrink_to_fit();
  auto neighboursOf = [&](uint32_t p, std::vector<uint32_t>& out) {  // of initial patch p
    for (const uint32_t* t = initialTriangles.begin(p); t != initialTriangles.end(p); ++t)
      for (int k = 0; k < 3; ++k) {
        uint32_t nd = node[scene.indices[3 * size_t(*t) + k]];
        for (const uint32_t* q = nodePatches.begin(nd); q != nodePatches.end(nd); ++q)
          if (*q != p) out.push_back(*q);
      }
  };

  // --- Merge slivers into the most similar neighbour (smallest first). ----------------------
  const double sliverArea = double(kSliver) * double(patchSize) * double(patchSize);
  UnionFind merged(initialCount);
  std::vector<std::vector<uint32_t>> members(initialCount);
  for (uint32_t p = 0; p < initialCount; ++p) members[p] = {p};
  auto unitNormal = [](const glm::dvec3& n) {
    double l = glm::length(n);
    return l > 0 ? n / l : glm::dvec3(0);
  };
  // Smallest first, each sliver into the neighbour of its surface with the closest normal,
  // within minDot; repeated while the result is still a sliver.
  auto mergeInto = [&](uint32_t p, uint32_t into) {
    merged.parent[p] = into;
    sums[into].area += sums[p].area;
    sums[into].normal += sums[p].normal;
    sums[into].centre += sums[p].centre;
    members[into].insert(members[into].end(), members[p].begin(), members[p].end());
    members[p] = {};
  };
  std::vector<uint32_t> around;
  auto mergeSlivers = [&](double minDot) {
    using Item = std::pair<int64_t, uint32_t>;  // area key, patch
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    for (uint32_t p = 0; p < initialCount; ++p)
      if (merged.parent[p] == p && sums[p].area < sliverArea) heap.emplace(areaKey(sums[p].area), p);
    while (!heap.empty()) {
      auto [key, p] = heap.top();
      heap.pop();
      const double area = sums[p].area;
      if (merged.parent[p] != p || areaKey(area) != key || area >= sliverArea) continue;
      around.clear();
      for (uint32_t m : members[p]) neighboursOf(m, around);
      const glm::dvec3 np = unitNormal(sums[p].normal);
      uint32_t best = kNone;
      double bestDot = -2;
      for (uint32_t q0 : around) {
        uint32_t q = merged.find(q0);
        if (q == p || sums[q].component != sums[p].component || sums[q].lightClass != sums[p].lightClass)
          continue;
        double d = glm::dot(np, unitNormal(sums[q].normal));
        if (area > 0 && d < minDot) continue;  // zero-area patches join any neighbour
        if (best == kNone || d > bestDot + kDotTie) {
          best = q, bestDot = d;
        } else if (d > bestDot - kDotTie) {
          const int64_t qa = areaKey(sums[q].area), ba = areaKey(sums[best].area);
          if (qa < ba || (qa == ba && q < best)) best = q, bestDot = std::max(bestDot, d);
        }
      }
      if (best == kNone) continue;
      mergeInto(p, best);
      if (sums[best].area < sliverArea) heap.emplace(areaKey(sums[best].area), best);
    }
  };
  // First into similar surfaces only; what is left (small curved or folded pieces, a few
  // per cent of the area) joins less similar neighbours, but never one facing away (the two
  // sides of a thin wall or leaf stay apart).
  for (double minDot : kMergeDots) mergeSlivers(minDot);

  // Clutter: separate objects smaller than a sliver (leaves, chain links, small parts) would
  // each stay a patch or several; the slivers of such objects that lie in one grid cell and
  // face within 60 degrees of each other share one patch. They share no vertices, so vertex
  // weights still never blend them with anything else.
  {
    std::vector<double> componentArea(
        nt ? *std::max_element(triComponent.begin(), triComponent.end()) + 1 : 0, 0.0);
    for (size_t t = 0; t < nt; ++t) componentArea[triComponent[t]] += tri[t].area;
    struct Clutter {
      uint64_t cell;
      int64_t area;
      uint32_t patch;
    };
    std::vector<Clutter> clutter;
    for (uint32_t p = 0; p < initialCount; ++p) {
      if (merged.parent[p] != p || !(sums[p].area > 0) || sums[p].area >= sliverArea ||
          sums[p].lightClass != 0 || componentArea[sums[p].component] >= sliverArea)
        continue;
      glm::dvec3 c = sums[p].centre / sums[p].area;
      uint64_t cell = 0;
      for (int axis = 0; axis < 3; ++axis)
        cell = (cell << 21) | uint64_t(std::clamp(std::floor((c[axis] - double(bounds.min[axis])) * invSize),
                                                  0.0, double((1 << 21) - 1)));
      clutter.push_back({cell, areaKey(sums[p].area), p});
    }
    std::sort(clutter.begin(), clutter.end(), [](const Clutter& x, const Clutter& y) {
      return x.cell != y.cell ? x.cell < y.cell : x.area != y.area ? x.area > y.area : x.patch < y.patch;
    });
    for (size_t begin = 0, end; begin < clutter.size(); begin = end) {
      for (end = begin; end < clutter.size() && clutter[end].cell == clutter[begin].cell;) ++end;
      for (size_t s = begin; s < end; ++s) {  // largest unmerged first, as the clusters above
        const uint32_t seed = clutter[s].patch;
        if (merged.parent[seed] != seed) continue;
        const glm::dvec3 n = unitNormal(sums[seed].normal);
        for (size_t j = s + 1; j < end; ++j) {
          const uint32_t q = clutter[j].patch;
          if (merged.parent[q] == q && glm::dot(n, unitNormal(sums[q].normal)) >= kClutterDot)
            mergeInto(q, seed);
        }
      }
    }
  }
  // Zero-area leftovers without any neighbour: into the nearest patch with area.
  std::vector<uint32_t> roots;
  for (uint32_t p = 0; p < initialCount; ++p)
    if (merged.parent[p] == p && sums[p].area > 0) roots.push_back(p);
  for (uint32_t p = 0; p < initialCount; ++p) {
    if (merged.parent[p] != p || sums[p].area > 0) continue;
    glm::vec3 c = tri[*initialTriangles.begin(p)].centroid;
    uint32_t best = roots.front();
    float bestD = INFINITY;
    for (uint32_t r : roots) {
      float d = glm::length(tri[*initialTriangles.begin(r)].centroid - c);
      if (d < bestD) bestD = d, best = r;
    }
    merged.parent[p] = best;
    members[best].insert(members[best].end(), members[p].begin(), members[p].end());
    members[p] = {};
  }
  progress("patches", 0.4);
  progress.throwIfCancelled();

  // --- Final patches: attributes, then Morton order. ----------------------------------------
  // Per triangle albedo (base colour x texture averaged over the triangle) and coverage
  // (alpha, for materials that are not opaque - as Material::meanAlbedo weights texels).
  static const SrgbTable srgb;
  const scene::Material defaultMaterial;
  auto materialOf = [&](size_t t) -> const scene::Material& {
    if (tri[t].primitive != kNone) return scene.materials[scene.primitives[tri[t].primitive].material];
    return scene.materials.empty() ? defaultMaterial : scene.materials[0];
  };
  // Pyramids per (texture, alpha-weighted) pair, to the coarsest level a triangle needs.
  std::vector<TexturePyramid> pyramids(2 * scene.textures.size());
  for (size_t i = 0; i < pyramids.size(); ++i) {
    const scene::Texture& tex = scene.textures[i / 2];
    if (tex.width && tex.height && tex.rgba8.size() == size_t(tex.width) * tex.height * 4)
      pyramids[i].base = &tex, pyramids[i].alphaWeighted = i % 2 == 1;
  }
  struct TextureUse {
    int pyramid = -1, level = 0, side = 0;
  };
  std::vector<TextureUse> use(nt);
  tbb::parallel_for(size_t(0), nt, [&](size_t t) {
    const scene::Material& m = materialOf(t);
    if (m.baseColorTexture < 0 || size_t(m.baseColorTexture) >= scene.textures.size()) return;
    const int pi = 2 * m.baseColorTexture + (m.alphaMode != scene::AlphaMode::Opaque ? 1 : 0);
    const TexturePyramid& pyr = pyramids[size_t(pi)];
    if (!pyr.base) return;
    const glm::vec2 e1 = vert(t, 1).uv - vert(t, 0).uv, e2 = vert(t, 2).uv - vert(t, 0).uv;
    double samples = kSamplesPerTexel * 0.5 * std::abs(double(e1.x) * e2.y - double(e1.y) * e2.x) *
                     pyr.base->width * pyr.base->height;
    const int top = pyr.maxLevel();
    int level = 0;
    while (level < top && samples > double(kMaxSide * kMaxSide)) samples *= 0.25, ++level;
    use[t].pyramid = pi, use[t].level = level;
    use[t].side =
        int(std::clamp(std::ceil(std::sqrt(std::min(samples, 1e6))), double(kMinSide), double(kMaxSide)));
  });
  {
    std::vector<int> needed(pyramids.size(), 0);
    for (const TextureUse& u : use)
      if (u.pyramid >= 0) needed[size_t(u.pyramid)] = std::max(needed[size_t(u.pyramid)], u.level);
    for (size_t i = 0; i < pyramids.size(); ++i)
      if (needed[i] > 0) pyramids[i].build(needed[i], srgb);
  }
  std::vector<glm::vec4> triAlbedo(nt);  // rgb, coverage
  tbb::parallel_for(size_t(0), nt, [&](size_t t) {
    const glm::vec3 factor = glm::vec3(materialOf(t).baseColorFactor);
    if (use[t].pyramid < 0) {
      triAlbedo[t] = glm::vec4(factor, 1.0f);
      return;
    }
    const TexturePyramid& pyr = pyramids[size_t(use[t].pyramid)];
    const glm::vec2 uv0 = vert(t, 0).uv, e1 = vert(t, 1).uv - uv0, e2 = vert(t, 2).uv - uv0;
    const int n = use[t].side;
    // n^2 sub-triangles of the barycentric grid, one jittered point in each.
    glm::dvec4 sum(0);
    uint64_t h = mix64(t);
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j)
        for (int down = 0; down < 2; ++down) {
          if (down && i + j > n - 2) continue;
          glm::vec2 c0 = down ? glm::vec2(i + 1, j) : glm::vec2(i, j);
          glm::vec2 c1 = down ? glm::vec2(i, j + 1) : glm::vec2(i + 1, j);
          glm::vec2 c2 = down ? glm::vec2(i + 1, j + 1) : glm::vec2(i, j + 1);
          h = mix64(h);
          float r1 = unitFloat(h), r2 = unitFloat(mix64(h ^ 0x5bd1e995u));
          if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
          glm::vec2 ab = (c0 + r1 * (c1 - c0) + r2 * (c2 - c0)) / float(n);
          sum += glm::dvec4(pyr.sample(use[t].level, uv0 + ab.x * e1 + ab.y * e2, srgb));
        }
    glm::vec3 mean = sum.w > 0 ? glm::vec3(glm::dvec3(sum) / sum.w) : glm::vec3(0);
    triAlbedo[t] = glm::vec4(factor * mean, float(sum.w / double(n * n)));
  });
  pyramids = {};
  use = {};
  progress.throwIfCancelled();

  std::vector<uint32_t> finalRoots;
  for (uint32_t p = 0; p < initialCount; ++p)
    if (merged.parent[p] == p) finalRoots.push_back(p);
  const size_t np = finalRoots.size();
  std::vector<Patch> patches(np);
  std::vector<std::vector<uint32_t>> patchTris(np);
  tbb::parallel_for(size_t(0), np, [&](size_t i) {
    std::vector<uint32_t>& tris = patchTris[i];
    for (uint32_t m : members[finalRoots[i]])
      tris.insert(tris.end(), initialTriangles.begin(m), initialTriangles.end(m));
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
      if (!isLight(t)) emission += a * kPi * glm::dvec3(materialOf(t).emissive);
      uint32_t mat = tri[t].primitive != kNone ? scene.primitives[tri[t].primitive].material : 0;
      auto it =
          std::find_if(byMaterial.begin(), byMaterial.end(), [&](const auto& e) { return e.first == mat; });
      if (it == byMaterial.end())
        byMaterial.emplace_back(mat, a);
      else
        it->second += a;
      if (areaKey(tri[t].area) > areaKey(tri[largest].area)) largest = t;
    }
    Patch& p = patches[i];
    p.area = float(area);
    p.centre = glm::vec3(centre / area);
    double nl = glm::length(normal);
    p.normal = nl > 1e-12 * area ? glm::vec3(normal / nl) : tri[largest].normal;
    p.material = std::max_element(byMaterial.begin(), byMaterial.end(), [&](const auto& x, const auto& y) {
                   const int64_t kx = areaKey(x.second), ky = areaKey(y.second);
                   return kx < ky || (kx == ky && x.first > y.first);
                 })->first;
    p.albedo = covered > 0 ? glm::clamp(glm::vec3(albedo / covered), 0.0f, 1.0f) : glm::vec3(0);
    p.emission = glm::vec3(emission / area);
    p.triangleCount = uint32_t(tris.size());
  });
  members = {};

  // By facing, then Morton order of the centres (ties keep the grouping order).
  std::vector<uint64_t> code(np);
  for (size_t i = 0; i < np; ++i) code[i] = patchOrderKey(patches[i], bounds);
  std::vector<uint32_t> order(np);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return code[x] < code[y]; });

  PatchSet set;
  set.patchSize = patchSize;
  set.samplesPerPatch = options.samplesPerPatch;
  set.patches.resize(np);
  set.triangles.reserve(nt);
  set.trianglePatch.assign(nt, 0);
  for (size_t i = 0; i < np; ++i) {
    Patch& p = set.patches[i] = patches[order[i]];
    p.firstTriangle = uint32_t(set.triangles.size());
    for (uint32_t t : patchTris[order[i]]) set.triangles.push_back(t), set.trianglePatch[t] = uint32_t(i);
  }
  patches = {};
  patchTris = {};
  progress("patches", 0.6);
  progress.throwIfCancelled();

  // --- Samples: stratified over the patch's area CDF, uniform within the triangle. ----------
  const uint32_t spp = options.samplesPerPatch;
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
      const Vertex &v0 = vert(t, 0), &v1 = vert(t, 1), &v2 = vert(t, 2);
      PatchSample& s = set.samples[i * spp + k];
      s.position = w0 * v0.position + w1 * v1.position + w2 * v2.position;
      glm::vec3 n = w0 * v0.normal + w1 * v1.normal + w2 * v2.normal;
      float nl = glm::length(n);
      s.normal = nl > 1e-20f ? n / nl : p.normal;
      if (glm::dot(s.normal, p.normal) < 0) s.normal = -s.normal;
    }
  });
  progress("patches", 0.7);
  progress.throwIfCancelled();

  // --- Vertex weights. -----------------------------------------------------------------------
  // Neighbours of final patches (through shared position nodes) and the triangles of each vertex.
  pairs.reserve(3 * nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) pairs.emplace_back(node[scene.indices[3 * t + k]], set.trianglePatch[t]);
  const Csr nodeFinal = buildCsr(nodeCount, pairs);
  pairs.clear();
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t nd = node[scene.indices[3 * t + k]];
      for (const uint32_t* q = nodeFinal.begin(nd); q != nodeFinal.end(nd); ++q)
        if (*q != set.trianglePatch[t]) pairs.emplace_back(set.trianglePatch[t], *q);
    }
  const Csr patchNeighbours = buildCsr(np, pairs);
  pairs.clear();
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) pairs.emplace_back(scene.indices[3 * t + k], set.trianglePatch[t]);
  const Csr vertexPatches = buildCsr(nv, pairs);  // the patches of a vertex's own triangles
  pairs = {};
  std::vector<bool> patchLight(np);
  for (size_t i = 0; i < np; ++i) patchLight[i] = isLight(set.triangles[set.patches[i].firstTriangle]);

  const float radius = kRadius * patchSize;
  set.vertexWeights.resize(nv);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 1024), [&](const tbb::blocked_range<size_t>& range) {
    std::vector<uint32_t> visited, queue;
    std::vector<std::pair<float, uint32_t>> candidates;
    for (size_t v = range.begin(); v != range.end(); ++v) {
      VertexPatchWeights& out = set.vertexWeights[v];
      if (vertexPatches.size(v) == 0) {  // not drawn: any valid entry
        out.patch[0] = 0, out.weight[0] = 1;
        continue;
      }
      const Vertex& vx = scene.vertices[v];
      glm::vec3 n = vx.normal;
      float nl = glm::length(n);
      n = nl > 1e-20f ? n / nl : set.patches[*vertexPatches.begin(v)].normal;
      bool allowLight = false, allowOther = false;
      visited.clear(), queue.clear(), candidates.clear();
      auto consider = [&](uint32_t q, bool own) {
        const Patch& p = set.patches[q];
        if (glm::dot(p.normal, n) <= kWeightCos) return false;
        float d = glm::length(p.centre - vx.position);
        float f = std::max(0.0f, 1.0f - d / radius);
        // A vertex's own patches always count a little (their centre may be far on big patches).
        float w = p.area * std::max(f * f, own ? 1e-2f : 0.0f);
        if (!(w > 0)) return false;
        candidates.emplace_back(w, q);
        return true;
      };
      for (const uint32_t* q = vertexPatches.begin(v); q != vertexPatches.end(v); ++q) {
        (patchLight[*q] ? allowLight : allowOther) = true;
        visited.push_back(*q), queue.push_back(*q);
        consider(*q, true);
      }
      for (size_t head = 0; head < queue.size() && visited.size() < kMaxVisited; ++head) {
        for (const uint32_t* q = patchNeighbours.begin(queue[head]); q != patchNeighbours.end(queue[head]);
             ++q) {
          if (std::find(visited.begin(), visited.end(), *q) != visited.end()) continue;
          visited.push_back(*q);
          if (!(patchLight[*q] ? allowLight : allowOther)) continue;
          if (consider(*q, false)) queue.push_back(*q);  // spread only through qualifying patches
        }
      }
      if (candidates.empty()) {  // e.g. shading normal far from every patch: its best own patch
        uint32_t best = *vertexPatches.begin(v);
        for (const uint32_t* q = vertexPatches.begin(v); q != vertexPatches.end(v); ++q)
          if (glm::dot(set.patches[*q].normal, n) > glm::dot(set.patches[best].normal, n)) best = *q;
        out.patch[0] = best, out.weight[0] = 1;
        continue;
      }
      const size_t keep = std::min<size_t>(4, candidates.size());
      std::partial_sort(candidates.begin(), candidates.begin() + keep, candidates.end(),
                        [&](const auto& x, const auto& y) {
                          const int64_t kx = areaKey(x.first), ky = areaKey(y.first);
                          return kx > ky || (kx == ky && x.second < y.second);
                        });
      double total = 0;
      for (size_t k = 0; k < keep; ++k) total += candidates[k].first;
      for (size_t k = 0; k < keep; ++k)
        out.patch[k] = candidates[k].second, out.weight[k] = float(candidates[k].first / total);
    }
  });
  progress("patches", 1.0);
  progress.throwIfCancelled();
  return set;
}

}  // namespace bounce::bake
