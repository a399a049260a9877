// The patch size and the render mesh: triangles longer than the patch size are refined with
// OpenSubdiv Far (bilinear scheme, uniform refinement), the rest are copied.
#include "engine/bake/refine.h"

#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <memory>
#include <unordered_map>

#include "engine/error.h"

namespace bounce::bake {

using scene::Scene;
using scene::Vertex;

namespace detail {

std::string sceneLabel(const Scene& scene) {
  return scene.source.empty() ? std::string("scene built in code") : scene.source.string();
}

void validateMesh(const Scene& scene, const char* stage) {
  auto fail = [&](const std::string& what) { throw Error(sceneLabel(scene) + ": " + stage + ": " + what); };
  if (scene.indices.size() % 3 != 0)
    fail("index count " + std::to_string(scene.indices.size()) + " is not a multiple of 3");
  if (scene.indices.size() > (size_t(1) << 31)) fail("more than 2^31 indices");
  const size_t nv = scene.vertices.size();
  for (size_t i = 0; i < scene.indices.size(); ++i)
    if (scene.indices[i] >= nv)
      fail("indices[" + std::to_string(i) + "] = " + std::to_string(scene.indices[i]) +
           " is not below the vertex count " + std::to_string(nv));
  for (size_t i = 0; i < nv; ++i) {
    const Vertex& v = scene.vertices[i];
    if (!std::isfinite(v.position.x + v.position.y + v.position.z) ||
        !std::isfinite(v.normal.x + v.normal.y + v.normal.z) || !std::isfinite(v.uv.x + v.uv.y))
      fail("vertices[" + std::to_string(i) + "] has a non-finite position, normal or uv");
  }
  // Primitive ranges: whole triangles inside the index list, pairwise disjoint.
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (size_t p = 0; p < scene.primitives.size(); ++p) {
    const scene::Primitive& prim = scene.primitives[p];
    const std::string name = "primitives[" + std::to_string(p) + "] '" + prim.name + "'";
    if (prim.firstIndex % 3 != 0 || prim.indexCount % 3 != 0 ||
        uint64_t(prim.firstIndex) + prim.indexCount > scene.indices.size())
      fail(name + ": index range [" + std::to_string(prim.firstIndex) + ", +" +
           std::to_string(prim.indexCount) + ") is not whole triangles inside the " +
           std::to_string(scene.indices.size()) + " indices");
    if (prim.material >= scene.materials.size())
      fail(name + ": material " + std::to_string(prim.material) + " is not below the material count " +
           std::to_string(scene.materials.size()));
    if (prim.indexCount) ranges.emplace_back(prim.firstIndex, uint64_t(prim.firstIndex) + prim.indexCount);
  }
  std::sort(ranges.begin(), ranges.end());
  for (size_t i = 1; i < ranges.size(); ++i)
    if (ranges[i].first < ranges[i - 1].second) fail("primitive index ranges overlap");
}

}  // namespace detail

namespace {

constexpr uint64_t kMaxIndices = uint64_t(1) << 31;
// One triangle refined to level L gives 3 * 4^(L-1) quads: level 10 is 786,432 (< 2^20).
constexpr int kMaxLevel = 10;
// Refined edges may exceed the patch size by this factor (rounding, near-square sub-quads are
// caught and refined one level more).
constexpr float kEdgeSlack = 1.002f;

double triangleArea(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  glm::dvec3 e1 = glm::dvec3(b) - glm::dvec3(a), e2 = glm::dvec3(c) - glm::dvec3(a);
  return 0.5 * glm::length(glm::cross(e1, e2));
}

uint32_t floatKey(float f) { return f == 0.0f ? 0u : std::bit_cast<uint32_t>(f); }  // -0 == +0

// Bit-identical position + normal + uv: vertices that may be welded without changing anything.
struct VertexKey {
  uint32_t v[8];
  bool operator==(const VertexKey& o) const { return std::memcmp(v, o.v, sizeof(v)) == 0; }
};
VertexKey keyOf(const Vertex& x) {
  return {{floatKey(x.position.x), floatKey(x.position.y), floatKey(x.position.z), floatKey(x.normal.x),
           floatKey(x.normal.y), floatKey(x.normal.z), floatKey(x.uv.x), floatKey(x.uv.y)}};
}
struct VertexKeyHash {
  size_t operator()(const VertexKey& k) const {
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (uint32_t x : k.v) h = (h ^ x) * 0x100000001b3ull, h ^= h >> 29;
    return size_t(h);
  }
};

// Collects vertices, welding bit-identical ones.
struct WeldedVertices {
  std::vector<Vertex> vertices;
  std::unordered_map<VertexKey, uint32_t, VertexKeyHash> index;
  uint32_t add(const Vertex& v) {
    auto [it, inserted] = index.try_emplace(keyOf(v), uint32_t(vertices.size()));
    if (inserted) vertices.push_back(v);
    return it->second;
  }
};

// The primvar OpenSubdiv interpolates (bilinear scheme: plain linear combinations).
struct Primvar {
  glm::vec3 position, normal;
  glm::vec2 uv;
  void Clear(void* = nullptr) { position = normal = glm::vec3(0), uv = glm::vec2(0); }
  void AddWithWeight(const Primvar& s, float w) {
    position += w * s.position, normal += w * s.normal, uv += w * s.uv;
  }
};

int levelFor(float longestEdge, float patchSize) {
  int level = 0;
  while (level < kMaxLevel && std::ldexp(double(longestEdge), -level) > double(patchSize)) ++level;
  return level;
}

uint64_t trianglesAtLevel(int level) { return level == 0 ? 1 : 6ull << (2 * (level - 1)); }

// One primitive (or the triangles outside every primitive), refined.
struct RefinedPart {
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;
};

class PartRefiner {
 public:
  explicit PartRefiner(float patchSize) : patchSize_(patchSize) {}

  RefinedPart refine(const Scene& scene, uint32_t firstIndex, uint32_t indexCount, bool keepTriangles) {
    // Weld the input so that triangles sharing an edge share it in OpenSubdiv's topology too.
    WeldedVertices in;
    const uint32_t n = indexCount / 3;
    tris_.resize(n);
    for (uint32_t t = 0; t < n; ++t)
      for (int k = 0; k < 3; ++k) tris_[t][k] = in.add(scene.vertices[scene.indices[firstIndex + 3 * t + k]]);
    in_ = &in.vertices;

    // Level per triangle; degenerate triangles (zero area, repeated vertex) are copied.
    std::vector<int> level(n, 0);
    if (!keepTriangles) {
      for (uint32_t t = 0; t < n; ++t) {
        const auto& tr = tris_[t];
        const glm::vec3 &a = (*in_)[tr[0]].position, &b = (*in_)[tr[1]].position, &c = (*in_)[tr[2]].position;
        if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2] || !(triangleArea(a, b, c) > 0)) continue;
        float longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
        level[t] = levelFor(longest, patchSize_);
      }
    }

    // Refine level by level; a triangle whose result still has a too-long edge (a near-square
    // sub-quad's diagonal) moves on to the next level.
    struct Ref {
      uint32_t batch = UINT32_MAX, first = 0, count = 0;
    };
    std::vector<Ref> where(n);
    batches_.clear();
    remap_.assign(in.vertices.size(), -1);
    for (int L = 1; L <= kMaxLevel; ++L) {
      std::vector<uint32_t> batch;
      for (uint32_t t = 0; t < n; ++t)
        if (level[t] == L) batch.push_back(t);
      if (batch.empty()) continue;
      std::vector<uint32_t> first, count;
      std::vector<bool> tooLong;
      refineBatch(L, batch, &first, &count, &tooLong);
      for (size_t i = 0; i < batch.size(); ++i) {
        if (tooLong[i] && L < kMaxLevel) {
          level[batch[i]] = L + 1;
        } else {
          where[batch[i]] = Ref{uint32_t(batches_.size() - 1), first[i], count[i]};
        }
      }
    }

    // Emit in the input's triangle order, welding again (shared edges of one batch, and
    // vertices that coincide between batches or with copied triangles).
    WeldedVertices out;
    RefinedPart part;
    for (uint32_t t = 0; t < n; ++t) {
      if (where[t].batch == UINT32_MAX) {
        for (int k = 0; k < 3; ++k) part.indices.push_back(out.add((*in_)[tris_[t][k]]));
      } else {
        const std::vector<Vertex>& soup = batches_[where[t].batch];
        for (uint32_t i = 3 * where[t].first; i < 3 * (where[t].first + where[t].count); ++i)
          part.indices.push_back(out.add(soup[i]));
      }
    }
    part.vertices = std::move(out.vertices);
    return part;
  }

 private:
  // Refines the triangles `batch` (indices into tris_) to `level` as one mesh; appends the
  // resulting triangle soup to batches_ and, per triangle, its range of soup triangles and
  // whether an edge exceeds the patch size.
  void refineBatch(int level, const std::vector<uint32_t>& batch, std::vector<uint32_t>* first,
                   std::vector<uint32_t>* count, std::vector<bool>* tooLong) {
    using namespace OpenSubdiv;
    std::vector<uint32_t> used;  // batch vertex -> input vertex
    std::vector<int> faceVerts(3 * batch.size());
    std::vector<int> vertsPerFace(batch.size(), 3);
    std::unique_ptr<Far::TopologyRefiner> refiner;
    // Shared vertices first (shared edges stay shared); should OpenSubdiv reject that topology,
    // every face on its own vertices (the output weld reconnects the bit-identical edges).
    for (bool separate : {false, true}) {
      used.clear();
      for (size_t i = 0; i < batch.size(); ++i)
        for (int k = 0; k < 3; ++k) {
          uint32_t v = tris_[batch[i]][k];
          if (separate) {
            faceVerts[3 * i + k] = int(used.size()), used.push_back(v);
            continue;
          }
          if (remap_[v] < 0) remap_[v] = int(used.size()), used.push_back(v);
          faceVerts[3 * i + k] = remap_[v];
        }
      if (!separate)
        for (uint32_t v : used) remap_[v] = -1;  // ready for the next batch
      Far::TopologyDescriptor desc;
      desc.numVertices = int(used.size());
      desc.numFaces = int(batch.size());
      desc.numVertsPerFace = vertsPerFace.data();
      desc.vertIndicesPerFace = faceVerts.data();
      Sdc::Options sdc;
      sdc.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_ONLY);
      using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
      refiner.reset(Factory::Create(desc, Factory::Options(Sdc::SCHEME_BILINEAR, sdc)));
      if (refiner) break;
    }
    if (!refiner)
      throw Error("refineScene: OpenSubdiv rejected a batch of " + std::to_string(batch.size()) +
                  " triangles");
    Far::TopologyRefiner::UniformOptions uniform(level);
    uniform.fullTopologyInLastLevel = false;
    refiner->RefineUniform(uniform);

    std::vector<Primvar> buffer(size_t(refiner->GetNumVerticesTotal()));
    for (size_t i = 0; i < used.size(); ++i) {
      const Vertex& v = (*in_)[used[i]];
      buffer[i] = Primvar{v.position, v.normal, v.uv};
    }
    Far::PrimvarRefiner primvars(*refiner);
    Primvar* src = buffer.data();
    for (int l = 1; l <= level; ++l) {
      Primvar* dst = src + refiner->GetLevel(l - 1).GetNumVertices();
      primvars.Interpolate(l, src, dst);
      src = dst;
    }
    const Far::TopologyLevel& last = refiner->GetLevel(level);

    // Group the last level's faces by their level-0 ancestor (children of one face are
    // contiguous in Far, but the counting sort does not rely on it).
    const int nf = last.GetNumFaces();
    std::vector<uint32_t> root(static_cast<size_t>(nf));
    for (int f = 0; f < nf; ++f) {
      int g = f;
      for (int l = level; l >= 1; --l) g = refiner->GetLevel(l).GetFaceParentFace(g);
      root[size_t(f)] = uint32_t(g);
    }
    std::vector<uint32_t> offset(batch.size() + 1, 0);
    for (int f = 0; f < nf; ++f) offset[root[size_t(f)] + 1] += 2;
    for (size_t i = 0; i < batch.size(); ++i) offset[i + 1] += offset[i];
    std::vector<uint32_t> cursor(offset.begin(), offset.end() - 1);

    std::vector<Vertex> soup(3 * size_t(offset.back()));
    std::vector<float> longest(batch.size(), 0.0f);
    auto vertexAt = [&](int v, uint32_t rootFace) {
      const Primvar& p = src[v];
      Vertex out{p.position, p.normal, p.uv};
      float len = glm::length(out.normal);
      if (len > 1e-20f && std::isfinite(len)) {
        out.normal /= len;
      } else {  // opposite normals cancelled: fall back to the face normal
        const auto& tr = tris_[batch[rootFace]];
        glm::vec3 fn = glm::cross((*in_)[tr[1]].position - (*in_)[tr[0]].position,
                                  (*in_)[tr[2]].position - (*in_)[tr[0]].position);
        float fl = glm::length(fn);
        out.normal = fl > 0 ? fn / fl : glm::vec3(0, 1, 0);
      }
      return out;
    };
    for (int f = 0; f < nf; ++f) {
      Far::ConstIndexArray fv = last.GetFaceVertices(f);
      const uint32_t r = root[size_t(f)];
      // Bilinear refinement of a triangle gives quads; split each along its shorter diagonal.
      Vertex q[4];
      for (int k = 0; k < 4; ++k) q[k] = vertexAt(fv[k], r);
      auto d2 = [](const Vertex& a, const Vertex& b) {
        glm::vec3 d = a.position - b.position;
        return glm::dot(d, d);
      };
      int tri[2][3];
      if (d2(q[0], q[2]) <= d2(q[1], q[3])) {
        tri[0][0] = 0, tri[0][1] = 1, tri[0][2] = 2, tri[1][0] = 0, tri[1][1] = 2, tri[1][2] = 3;
      } else {
        tri[0][0] = 0, tri[0][1] = 1, tri[0][2] = 3, tri[1][0] = 1, tri[1][1] = 2, tri[1][2] = 3;
      }
      for (auto& t : tri) {
        uint32_t at = cursor[r]++;
        for (int k = 0; k < 3; ++k) {
          soup[3 * size_t(at) + k] = q[t[k]];
          longest[r] = std::max(longest[r], d2(q[t[k]], q[t[(k + 1) % 3]]));
        }
      }
    }
    first->resize(batch.size()), count->resize(batch.size()), tooLong->resize(batch.size());
    const float limit = patchSize_ * kEdgeSlack;
    for (size_t i = 0; i < batch.size(); ++i) {
      (*first)[i] = offset[i], (*count)[i] = offset[i + 1] - offset[i];
      (*tooLong)[i] = std::sqrt(longest[i]) > limit;
    }
    batches_.push_back(std::move(soup));
  }

  float patchSize_;
  const std::vector<Vertex>* in_ = nullptr;
  std::vector<std::array<uint32_t, 3>> tris_;
  std::vector<std::vector<Vertex>> batches_;  // triangle soups, 3 vertices per triangle
  std::vector<int> remap_;
};

}  // namespace

float patchSizeForCount(const Scene& scene, uint32_t targetCount) {
  if (targetCount == 0 || targetCount > 1000000)
    throw Error("patch target count " + std::to_string(targetCount) + ": expected 1..1000000");
  detail::validateMesh(scene, "patch size");
  double area = 0;
  for (size_t t = 0; t < scene.triangleCount(); ++t)
    area += triangleArea(scene.vertices[scene.indices[3 * t]].position,
                         scene.vertices[scene.indices[3 * t + 1]].position,
                         scene.vertices[scene.indices[3 * t + 2]].position);
  if (!(area > 0) || !std::isfinite(area))
    throw Error(detail::sceneLabel(scene) +
                ": patch size: the scene has no triangle area to cut into patches");
  float size = float(std::sqrt(area / targetCount));
  if (!(size > 0) || !std::isfinite(size))
    throw Error(detail::sceneLabel(scene) + ": patch size for " + std::to_string(targetCount) +
                " patches is not a finite number > 0");
  return size;
}

Scene refineScene(const Scene& scene, float patchSize, const Progress& progress) {
  if (!(patchSize > 0) || !std::isfinite(patchSize))
    throw Error("refineScene: patch size " + std::to_string(patchSize) + ": expected a finite number > 0");
  detail::validateMesh(scene, "refineScene");

  // Parts: every primitive in order, then the triangles outside every primitive (copied).
  struct Part {
    uint32_t firstIndex, indexCount;
    int primitive;
  };
  std::vector<Part> parts;
  std::vector<bool> covered(scene.triangleCount(), false);
  for (size_t p = 0; p < scene.primitives.size(); ++p) {
    const scene::Primitive& prim = scene.primitives[p];
    parts.push_back({prim.firstIndex, prim.indexCount, int(p)});
    std::fill(covered.begin() + prim.firstIndex / 3,
              covered.begin() + (prim.firstIndex + prim.indexCount) / 3, true);
  }
  std::vector<uint32_t> loose;  // indices of uncovered triangles
  for (size_t t = 0; t < covered.size(); ++t)
    if (!covered[t]) loose.insert(loose.end(), &scene.indices[3 * t], &scene.indices[3 * t] + 3);

  // The refined size before refining (the first guess of the level; a few triangles may go
  // one level further, checked again below).
  uint64_t predicted = 0;
  for (const Part& part : parts) {
    if (scene.primitives[size_t(part.primitive)].areaLight) {
      predicted += part.indexCount;
      continue;
    }
    for (uint32_t i = part.firstIndex; i < part.firstIndex + part.indexCount; i += 3) {
      const glm::vec3 &a = scene.vertices[scene.indices[i]].position,
                      &b = scene.vertices[scene.indices[i + 1]].position,
                      &c = scene.vertices[scene.indices[i + 2]].position;
      float longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
      predicted += 3 * trianglesAtLevel(levelFor(longest, patchSize));
    }
  }
  predicted += loose.size();
  if (predicted > kMaxIndices)
    throw Error(detail::sceneLabel(scene) + ": refineScene: patch size " + std::to_string(patchSize) +
                " would make " + std::to_string(predicted) +
                " indices (more than 2^31); use a larger patch size");

  std::vector<RefinedPart> refined(parts.size());
  std::atomic<size_t> done{0};
  progress("refine", 0.0);
  tbb::parallel_for(size_t(0), parts.size(), [&](size_t i) {
    progress.throwIfCancelled();
    const Part& part = parts[i];
    PartRefiner refiner(patchSize);
    refined[i] = refiner.refine(scene, part.firstIndex, part.indexCount,
                                scene.primitives[size_t(part.primitive)].areaLight);
    progress("refine", double(++done) / double(parts.size()));
  });
  progress.throwIfCancelled();

  Scene out;
  out.source = scene.source;
  out.primitives = scene.primitives;
  out.materials = scene.materials;
  out.textures = scene.textures;
  out.lights = scene.lights;
  out.cameras = scene.cameras;
  out.bounds = scene.bounds;
  out.warnings = scene.warnings;
  out.droppedDegenerateTriangles = scene.droppedDegenerateTriangles;
  uint64_t indexTotal = loose.size(), vertexTotal = loose.size();
  for (const RefinedPart& r : refined) indexTotal += r.indices.size(), vertexTotal += r.vertices.size();
  if (indexTotal > kMaxIndices)
    throw Error(detail::sceneLabel(scene) + ": refineScene: patch size " + std::to_string(patchSize) +
                " makes " + std::to_string(indexTotal) +
                " indices (more than 2^31); use a larger patch size");
  out.indices.reserve(indexTotal);
  out.vertices.reserve(vertexTotal);
  for (size_t i = 0; i < parts.size(); ++i) {
    const uint32_t base = uint32_t(out.vertices.size());
    scene::Primitive& prim = out.primitives[size_t(parts[i].primitive)];
    prim.firstIndex = uint32_t(out.indices.size());
    prim.indexCount = uint32_t(refined[i].indices.size());
    for (uint32_t idx : refined[i].indices) out.indices.push_back(base + idx);
    out.vertices.insert(out.vertices.end(), refined[i].vertices.begin(), refined[i].vertices.end());
    refined[i] = {};
  }
  if (!loose.empty()) {  // outside every primitive: copied, welded like the rest
    WeldedVertices weld;
    const uint32_t base = uint32_t(out.vertices.size());
    for (uint32_t v : loose) out.indices.push_back(base + weld.add(scene.vertices[v]));
    out.vertices.insert(out.vertices.end(), weld.vertices.begin(), weld.vertices.end());
  }
  if (out.bounds.empty() && !out.vertices.empty())
    for (const Vertex& v : out.vertices) out.bounds.extend(v.position);
  progress("refine", 1.0);
  return out;
}

}  // namespace bounce::bake
