// Form factors, sender-sample form factors and the vertex gather (form_factors.h): the inputs
// validated, the rows traced (ray_tracer.h) in the ray scene (ray_scene.h); and F's statistics.
#include "engine/bake/form_factors.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "engine/bake/ray_scene.h"
#include "engine/bake/ray_sequence.h"
#include "engine/bake/ray_tracer.h"
#include "engine/error.h"

namespace bounce::bake {
namespace {

using namespace rays;

constexpr const char* kStage = "form factors";
constexpr const char* kVertexGatherStage = "vertex gather";
constexpr const char* kSenderStage = "sender samples";
constexpr uint32_t kMinRays = 16, kMaxRays = 1u << 20;

// ---- Validation --------------------------------------------------------------------------------

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void validate(const scene::Scene& s, const PatchSet& ps, const FormFactorOptions& o) {
  if (o.raysPerPatch < kMinRays || o.raysPerPatch > kMaxRays)
    fail("raysPerPatch " + std::to_string(o.raysPerPatch) + " is outside " + std::to_string(kMinRays) + ".." +
         std::to_string(kMaxRays));
  if (o.jobs > 4096) fail("jobs " + std::to_string(o.jobs) + " is absurd (0 = all cores, at most 4096)");
  if (ps.patches.empty()) fail("the patch set has no patches");
  if (ps.patches.size() > kPatchMask) fail("too many patches (" + std::to_string(ps.patches.size()) + ")");
  if (!(std::isfinite(ps.patchSize) && ps.patchSize > 0))
    fail("patch size " + std::to_string(ps.patchSize) + " is not finite and > 0");
  if (s.indices.size() % 3 != 0)
    fail("the render scene's index count " + std::to_string(s.indices.size()) + " is not a multiple of 3");
  size_t triangles = s.indices.size() / 3;
  if (triangles > kPatchMask) fail("too many render triangles (" + std::to_string(triangles) + ")");
  if (ps.trianglePatch.size() != triangles)
    fail("trianglePatch has " + std::to_string(ps.trianglePatch.size()) + " entries for " +
         std::to_string(triangles) + " render triangles (a patch set of another mesh?)");
  for (size_t i = 0; i < s.indices.size(); ++i)
    if (s.indices[i] >= s.vertices.size())
      fail("render index " + std::to_string(i) + " = " + std::to_string(s.indices[i]) + " is out of range (" +
           std::to_string(s.vertices.size()) + " vertices)");
  for (size_t v = 0; v < s.vertices.size(); ++v)
    if (!finite(s.vertices[v].position)) fail("render vertex " + std::to_string(v) + " is not finite");
  for (size_t p = 0; p < s.primitives.size(); ++p) {
    const scene::Primitive& prim = s.primitives[p];
    if (uint64_t(prim.firstIndex) + prim.indexCount > s.indices.size() || prim.firstIndex % 3 ||
        prim.indexCount % 3)
      fail("primitive " + std::to_string(p) + " (" + prim.name +
           ") has an index range outside the triangle list");
    if (prim.material >= s.materials.size())
      fail("primitive " + std::to_string(p) + " (" + prim.name + ") names material " +
           std::to_string(prim.material) + " of " + std::to_string(s.materials.size()));
  }
  for (size_t t = 0; t < triangles; ++t)
    if (ps.trianglePatch[t] >= ps.patches.size())
      fail("render triangle " + std::to_string(t) + " maps to patch " + std::to_string(ps.trianglePatch[t]) +
           " of " + std::to_string(ps.patches.size()));
  for (size_t i = 0; i < ps.patches.size(); ++i) {
    const Patch& p = ps.patches[i];
    std::string name = "patch " + std::to_string(i);
    if (p.triangleCount == 0) fail(name + " has no triangles");
    if (uint64_t(p.firstTriangle) + p.triangleCount > ps.triangles.size())
      fail(name + " has a triangle range outside PatchSet::triangles");
    if (!(std::isfinite(p.area) && p.area > 0)) fail(name + " has area " + std::to_string(p.area));
    if (!finite(p.normal) || glm::dot(p.normal, p.normal) < 0.25f) fail(name + " has no unit normal");
    for (uint32_t k = 0; k < p.triangleCount; ++k) {
      uint32_t t = ps.triangles[p.firstTriangle + k];
      if (t >= triangles)
        fail(name + " names render triangle " + std::to_string(t) + " of " + std::to_string(triangles));
      if (ps.trianglePatch[t] != i)
        fail(name + " lists render triangle " + std::to_string(t) + ", which trianglePatch maps to patch " +
             std::to_string(ps.trianglePatch[t]));
    }
  }
}

}  // namespace

SparseMatrix computeFormFactors(const scene::Scene& renderScene, const PatchSet& patches,
                                const FormFactorOptions& options, const Progress& progress,
                                FormFactorStats* stats) {
  auto start = std::chrono::steady_clock::now();
  validate(renderScene, patches, options);
  progress.throwIfCancelled();
  progress(kStage, 0.0);

  const uint32_t N = uint32_t(patches.size());
  RayScene rs;
  buildRayScene(renderScene, patches, rs);
  progress.throwIfCancelled();
  const Tracer tracer{renderScene, patches, options, rs.rtc.get(), rs.hitInfoById};
  SparseMatrix F = traceRows(N, N, N, options.jobs, kStage, progress,
                             [&](uint32_t i, Scratch& sc, RowBlock& out) { tracer.tracePatch(i, sc, out); });
  checkDevice(rs.device.get(), "tracing");

  if (stats) {
    *stats = formFactorStats(F, patches);
    stats->rays = uint64_t(N) * options.raysPerPatch;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  progress(kStage, 1.0);
  return F;
}

SparseMatrix computeSenderSampleFormFactors(const scene::Scene& renderScene, const PatchSet& patches,
                                            const FormFactorOptions& options, const Progress& progress) {
  validate(renderScene, patches, options);
  const uint32_t N = uint32_t(patches.size()), S = patches.samplesPerPatch;
  if (S == 0 || patches.samples.size() != size_t(N) * S)
    throw Error("form factors: " + std::to_string(patches.samples.size()) + " samples for " + std::to_string(N) +
                " patches of " + std::to_string(S));
  if (uint64_t(N) * S > kPatchMask) throw Error("form factors: too many sender samples");
  progress.throwIfCancelled();
  progress(kSenderStage, 0.0);
  RayScene rs;
  buildRayScene(renderScene, patches, rs);
  progress.throwIfCancelled();
  Tracer tracer{renderScene, patches, options, rs.rtc.get(), rs.hitInfoById};
  tracer.senderSamples = true;
  SparseMatrix F = traceRows(N, N * S, N * S, options.jobs, kSenderStage, progress,
                             [&](uint32_t i, Scratch& sc, RowBlock& out) { tracer.tracePatch(i, sc, out); });
  checkDevice(rs.device.get(), "tracing");
  progress(kSenderStage, 1.0);
  return F;
}

SparseMatrix computeVertexGather(const scene::Scene& renderScene, const PatchSet& patches,
                                 const VertexGatherOptions& options, const Progress& progress) {
  if (options.rays < kMinVertexGatherRays || options.rays > kMaxVertexGatherRays)
    throw Error("vertex gather: " + std::to_string(options.rays) + " rays per vertex is outside " +
                std::to_string(kMinVertexGatherRays) + ".." + std::to_string(kMaxVertexGatherRays));
  if (options.jobs > 4096) throw Error("vertex gather: jobs " + std::to_string(options.jobs) + " is absurd");
  FormFactorOptions ffOptions;
  ffOptions.raysPerPatch = kMinRays;
  validate(renderScene, patches, ffOptions);
  const uint32_t V = uint32_t(renderScene.vertices.size());
  if (patches.vertexWeights.size() != V)
    throw Error("vertex gather: " + std::to_string(patches.vertexWeights.size()) + " vertex weights for " +
                std::to_string(V) + " render vertices");
  progress.throwIfCancelled();
  progress(kVertexGatherStage, 0.0);
  RayScene rs;
  buildRayScene(renderScene, patches, rs);
  progress.throwIfCancelled();
  std::vector<uint32_t> firstTriangle(V, UINT32_MAX);
  for (size_t i = renderScene.indices.size(); i-- > 0;) firstTriangle[renderScene.indices[i]] = uint32_t(i / 3);
  const Tracer tracer{renderScene, patches, ffOptions, rs.rtc.get(), rs.hitInfoById, &firstTriangle};
  SparseMatrix G = traceRows(V, uint32_t(patches.size()), uint32_t(patches.size()), options.jobs,
                             kVertexGatherStage, progress, [&](uint32_t v, Scratch& sc, RowBlock& out) {
                               tracer.traceVertex(v, options.rays, options.seed, sc, out);
                             });
  checkDevice(rs.device.get(), "tracing");
  progress(kVertexGatherStage, 1.0);
  return G;
}

glm::vec4 detail::rayCoordinates(uint32_t seed, uint32_t patch, uint32_t ray) {
  return rays::rayCoordinates(ray, rays::Seeds4D(seed, patch));
}

FormFactorStats formFactorStats(const SparseMatrix& F, const PatchSet& patches) {
  const uint32_t N = F.rows;
  if (F.cols != N) fail("F is " + std::to_string(F.rows) + " x " + std::to_string(F.cols) + ", not square");
  if (N != patches.size())
    fail("F has " + std::to_string(N) + " rows for " + std::to_string(patches.size()) + " patches");
  if (F.rowStart.size() != size_t(N) + 1 || F.rowStart[0] != 0 || F.rowStart[N] != F.value.size() ||
      F.column.size() != F.value.size())
    fail("F's row starts do not match its " + std::to_string(F.value.size()) + " values");
  for (uint32_t i = 0; i < N; ++i)
    if (F.rowStart[i] > F.rowStart[i + 1]) fail("F's row starts decrease at row " + std::to_string(i));
  for (uint32_t c : F.column)
    if (c >= N) fail("F has column " + std::to_string(c) + " of " + std::to_string(N));

  FormFactorStats st;
  if (N == 0) return st;
  st.rowSumMin = std::numeric_limits<double>::infinity();
  st.rowSumMax = -std::numeric_limits<double>::infinity();
  double sumOfSums = 0;
  for (uint32_t i = 0; i < N; ++i) {
    double s = F.rowSum(i);
    st.rowSumMin = std::min(st.rowSumMin, s);
    st.rowSumMax = std::max(st.rowSumMax, s);
    sumOfSums += s;
  }
  st.rowSumMean = sumOfSums / N;

  // Reciprocity A_i F_ij = A_j F_ji over all ordered pairs: row i of F merged with row i of F^T
  // (which holds F_ji), so pairs present on one side only count fully.
  std::vector<uint64_t> tStart(size_t(N) + 1, 0);
  for (uint32_t c : F.column) ++tStart[c + 1];
  for (uint32_t i = 0; i < N; ++i) tStart[i + 1] += tStart[i];
  std::vector<uint32_t> tColumn(F.value.size());
  std::vector<float> tValue(F.value.size());
  {
    std::vector<uint64_t> fill(tStart.begin(), tStart.end() - 1);
    for (uint32_t i = 0; i < N; ++i)
      for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) {
        uint64_t at = fill[F.column[k]]++;
        tColumn[at] = i;  // ascending, since rows are visited in order
        tValue[at] = F.value[k];
      }
  }
  auto sortedRow = [](const uint32_t* col, uint64_t n) {
    for (uint64_t k = 1; k < n; ++k)
      if (col[k] <= col[k - 1]) return false;
    return true;
  };
  double diff = 0, sum = 0;
  for (uint32_t i = 0; i < N; ++i) {
    double Ai = patches.patches[i].area;
    uint64_t a = F.rowStart[i], aEnd = F.rowStart[i + 1], b = tStart[i], bEnd = tStart[i + 1];
    if (!sortedRow(F.column.data() + a, aEnd - a))
      fail("F's columns are not ascending in row " + std::to_string(i));
    while (a < aEnd || b < bEnd) {
      uint32_t ja = a < aEnd ? F.column[a] : UINT32_MAX, jb = b < bEnd ? tColumn[b] : UINT32_MAX;
      uint32_t j = std::min(ja, jb);
      double fij = ja == j ? double(F.value[a++]) : 0.0;
      double fji = jb == j ? double(tValue[b++]) : 0.0;
      double x = Ai * fij, y = double(patches.patches[j].area) * fji;
      diff += std::fabs(x - y);
      sum += x + y;
    }
  }
  st.reciprocityError = sum > 0 ? diff / sum : 0.0;
  return st;
}

}  // namespace bounce::bake
