#include "engine/bake/form_factors.h"

#include <embree3/rtcore.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#if defined(__x86_64__) || defined(_M_X64) || defined(__i386__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#define BOUNCE_FF_X86 1
#endif

#include "engine/error.h"

namespace bounce::bake {
namespace {

constexpr const char* kStage = "form factors";
constexpr const char* kVertexGatherStage = "vertex gather";
constexpr const char* kSenderStage = "sender samples";
constexpr uint32_t kMinRays = 16, kMaxRays = 1u << 20;
// Per-triangle hit info: the patch in the low 31 bits, this bit when a hit on the back side counts
// too (double-sided material).
constexpr uint32_t kBackCounts = 0x80000000u;
constexpr uint32_t kPatchMask = 0x7fffffffu;
constexpr unsigned kBatch = 256;  // rays per rtcIntersect1M call

[[noreturn]] void fail(const std::string& what) { throw Error(std::string(kStage) + ": " + what); }

// ---- Deterministic randomness -------------------------------------------------------------------
// Every number a ray uses is a function of (seed, patch, ray index) only, so F does not depend on
// the thread count or on the order in which patches are traced.

uint32_t mix32(uint32_t x) {  // a 32-bit avalanche mix (xorshift-multiply rounds)
  x ^= x >> 16;
  x *= 0x21f0aaadu;
  x ^= x >> 15;
  x *= 0x735a2d97u;
  x ^= x >> 15;
  return x;
}

uint32_t reverseBits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  return __builtin_bswap32(x);
}

// Hash-based Owen scrambling (Burley 2020, "Practical Hash-based Owen Scrambling"). This
// permutation of 32-bit words changes each bit only as a function of the bits below it (adding a
// seed, xor with multiples by even numbers); on bit-reversed values that is a nested uniform
// scramble of the binary digits of a point in [0,1): each digit is flipped depending on the
// digits above it. Applied to the sample index (also reversed) it shuffles aligned blocks of
// points, keeping the net property of every block of 2^k points.
uint32_t lowToHighPermute(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

float unitFloat(uint32_t x) { return float(x >> 8) * 0x1p-24f; }  // [0, 1)

// The first four Sobol dimensions as direction numbers from their primitive polynomials and
// initial values (Joe & Kuo's table: dimension 2 is x + 1, 3 is x^2 + x + 1 with m = 1, 3, 4 is
// x^3 + x + 1 with m = 1, 3, 1), as byte tables: a Sobol coordinate is linear over GF(2) in the
// index bits.
struct Sobol4Tables {
  uint32_t byte[4][4][256] = {};  // [dimension][index byte][byte value]
  constexpr Sobol4Tables() {
    struct Poly {
      int degree;
      uint32_t a;  // inner coefficients a_1 .. a_{s-1}, a_1 the highest bit
      uint32_t m[3];
    };
    const Poly polys[3] = {{1, 0, {1}}, {2, 1, {1, 3}}, {3, 1, {1, 3, 1}}};
    uint32_t v[4][32] = {};
    for (int k = 0; k < 32; ++k) v[0][k] = 1u << (31 - k);  // van der Corput
    for (int d = 1; d < 4; ++d) {
      const Poly& p = polys[d - 1];
      uint32_t m[32] = {};
      for (int k = 0; k < 32; ++k) {
        if (k < p.degree) {
          m[k] = p.m[k];
          continue;
        }
        uint32_t x = m[k - p.degree] ^ (m[k - p.degree] << p.degree);
        for (int j = 1; j < p.degree; ++j)
          if ((p.a >> (p.degree - 1 - j)) & 1) x ^= m[k - j] << j;
        m[k] = x;
      }
      for (int k = 0; k < 32; ++k) v[d][k] = m[k] << (31 - k);
    }
    for (int d = 0; d < 4; ++d)
      for (int b = 0; b < 4; ++b)
        for (uint32_t x = 0; x < 256; ++x) {
          uint32_t r = 0;
          for (int bit = 0; bit < 8; ++bit)
            if ((x >> bit) & 1) r ^= v[d][8 * b + bit];
          byte[d][b][x] = r;
        }
  }
  constexpr uint32_t operator()(int d, uint32_t i) const {
    return byte[d][0][i & 255] ^ byte[d][1][(i >> 8) & 255] ^ byte[d][2][(i >> 16) & 255] ^
           byte[d][3][i >> 24];
  }
};
constexpr Sobol4Tables kSobol4;  // built by the compiler

// The per-patch seeds: one for the index shuffle, one scramble per dimension.
struct Seeds4D {
  uint32_t shuffle, dim[4];
  Seeds4D(uint32_t seed, uint32_t patch) {
    uint32_t p = mix32(mix32(seed * 0x9e3779b9u + 0x7f4a7c15u) ^ (patch * 0x85ebca6bu + 0xc2b2ae35u));
    shuffle = mix32(p ^ 0x5851f42du);
    for (uint32_t d = 0; d < 4; ++d) dim[d] = mix32(p ^ (0x14057b7eu + 0x9e3779b9u * d));
  }
};

// Ray `index` of a patch: a point of the shuffled, Owen-scrambled 4D Sobol sequence. Its first
// two coordinates (a (0,2)-sequence, the best stratified pair) choose the direction, the other
// two the position (a (2,2)-sequence); jointly the 4D points are stratified as well, which
// lowered the variance of F by 1.6-7 times against independent 2D strata for direction and
// position (measured on cube faces, 1024-4096 rays).
glm::vec4 rayCoordinates(uint32_t index, const Seeds4D& s) {
  uint32_t i = reverseBits(lowToHighPermute(reverseBits(index), s.shuffle));
  glm::vec4 u;
  for (int d = 0; d < 4; ++d)
    u[d] = unitFloat(reverseBits(lowToHighPermute(reverseBits(kSobol4(d, i)), s.dim[d])));
  return u;
}

// Cosine-weighted hemisphere direction (z up) through the concentric square-to-disk map, which
// keeps strata compact.
glm::vec3 cosineHemisphere(glm::vec2 u) {
  float a = 2 * u.x - 1, b = 2 * u.y - 1;
  float r, phi;
  if (a == 0 && b == 0) return {0, 0, 1};
  if (std::fabs(a) > std::fabs(b)) {
    r = a;
    phi = 0.785398163f * (b / a);
  } else {
    r = b;
    phi = 1.570796327f - 0.785398163f * (a / b);
  }
  float x = r * std::cos(phi), y = r * std::sin(phi);
  return {x, y, std::sqrt(std::max(0.0f, 1 - x * x - y * y))};
}

// An orthonormal basis around the unit vector n without a branch on a chosen axis (Duff et al.
// 2017).
void basis(const glm::vec3& n, glm::vec3& t, glm::vec3& b) {
  float sign = std::copysign(1.0f, n.z);
  float a = -1.0f / (sign + n.z);
  float c = n.x * n.y * a;
  t = {1 + sign * n.x * n.x * a, sign * c, -sign * n.x};
  b = {c, sign + n.y * n.y * a, -n.y};
}

// ---- Embree ------------------------------------------------------------------------------------

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};
using DevicePtr = std::unique_ptr<RTCDeviceTy, DeviceDeleter>;
using ScenePtr = std::unique_ptr<RTCSceneTy, SceneDeleter>;

void checkDevice(RTCDevice device, const char* what) {
  RTCError e = rtcGetDeviceError(device);
  if (e == RTC_ERROR_NONE) return;
  if (e == RTC_ERROR_OUT_OF_MEMORY) fail(std::string(what) + ": Embree is out of memory");
  fail(std::string(what) + ": Embree error " + std::to_string(int(e)));
}

// What the alpha-test filter of the masked geometry needs, per primID: the uv of its corners and
// its material's alpha parameters (copied so the filter touches one record and the texels).
struct MaskMaterial {
  float alphaFactor = 1, cutoff = 0.5f;
  const scene::Texture* texture = nullptr;  // null: the factor alone
};
struct MaskTriangle {
  glm::vec2 uv[3];
  uint32_t material;
};
struct MaskData {
  std::vector<MaskMaterial> materials;  // per scene material
  std::vector<MaskTriangle> triangles;  // per primID of the masked geometry
};

// Alpha of a MASK material at a hit: baseColorFactor.a times the nearest texel's alpha at the
// interpolated uv (repeat wrapping). Below alphaCutoff the surface is a hole for the ray, as it is
// for the shadow maps and forward shading.
bool maskedOut(const MaskData& data, uint32_t prim, float u, float v) {
  const MaskTriangle& t = data.triangles[prim];
  const MaskMaterial& m = data.materials[t.material];
  float alpha = m.alphaFactor;
  if (const scene::Texture* tex = m.texture) {
    glm::vec2 uv = (1 - u - v) * t.uv[0] + u * t.uv[1] + v * t.uv[2];
    float fx = uv.x - std::floor(uv.x), fy = uv.y - std::floor(uv.y);
    uint32_t x = std::min(uint32_t(fx * float(tex->width)), tex->width - 1);
    uint32_t y = std::min(uint32_t(fy * float(tex->height)), tex->height - 1);
    alpha *= float(tex->rgba8[(size_t(y) * tex->width + x) * 4 + 3]) * (1.0f / 255.0f);
  }
  return alpha < m.cutoff;
}

void alphaFilter(const RTCFilterFunctionNArguments* args) {
  const MaskData& data = *static_cast<const MaskData*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    if (maskedOut(data, RTCHitN_primID(args->hit, args->N, i), RTCHitN_u(args->hit, args->N, i),
                  RTCHitN_v(args->hit, args->N, i)))
      args->valid[i] = 0;
  }
}

// Keeps FTZ/DAZ on while a thread traces (Embree's advice; denormals slow traversal), restoring
// the thread's previous mode afterwards. Every tracing thread sets the same mode, so results stay
// independent of which thread traces a patch.
struct FlushDenormals {
#ifdef BOUNCE_FF_X86
  unsigned saved = _mm_getcsr();
  FlushDenormals() {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FlushDenormals() { _mm_setcsr(saved); }
#endif
};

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

// ---- Tracing -----------------------------------------------------------------------------------

// One triangle of the patch being traced, ready for sampling.
struct SampleTriangle {
  glm::vec3 v0, e1, e2;  // v0 + b1 e1 + b2 e2
  glm::vec3 n, t, b;     // unit normal oriented like the patch, and a basis around it
  float offset;          // origin offset along n
};

// A block of consecutive rows, written by one task.
struct RowBlock {
  std::vector<uint32_t> rowLength;
  std::vector<uint32_t> column;
  std::vector<float> value;
};

struct Scratch {
  std::vector<uint32_t> count;    // per patch, zero between rows
  std::vector<uint32_t> touched;  // patches with a non-zero count in this row
  std::vector<SampleTriangle> tris;
  std::vector<float> cdf;
  std::vector<RTCRayHit> rays;
};

struct Tracer {
  const scene::Scene& scene;
  const PatchSet& ps;
  const FormFactorOptions& options;
  RTCScene rtc;
  const std::vector<uint32_t>* const* hitInfo;  // per Embree geometry ID: per primID
  const std::vector<uint32_t>* firstTriangle = nullptr;  // vertex gather: per vertex, its first triangle
  // Sender samples: counts go to (patch j, the nearest of j's samplesPerPatch samples to the hit
  // point), column j * samplesPerPatch + s, instead of to j.
  bool senderSamples = false;

  // Traces sc.rays[0..n) and counts their hits per patch (sc.count, sc.touched).
  void countHits(Scratch& sc, uint32_t n) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    rtcIntersect1M(rtc, &ctx, sc.rays.data(), n, sizeof(RTCRayHit));
    for (uint32_t k = 0; k < n; ++k) {
      const RTCRayHit& rh = sc.rays[k];
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;  // escaped: counts nowhere
      uint32_t info = (*hitInfo[rh.hit.geomID])[rh.hit.primID];
      // Embree's Ng is (v1 - v0) x (v2 - v0): it points to the counter-clockwise (front) side.
      float facing = rh.ray.dir_x * rh.hit.Ng_x + rh.ray.dir_y * rh.hit.Ng_y + rh.ray.dir_z * rh.hit.Ng_z;
      if (!(facing < 0) && !(info & kBackCounts)) continue;  // the back of a one-sided surface absorbs
      uint32_t j = info & kPatchMask;
      if (senderSamples) j = nearestSample(j, rh);
      if (sc.count[j]++ == 0) sc.touched.push_back(j);
    }
  }

  // The column of the sample of patch j nearest to the hit of rh.
  uint32_t nearestSample(uint32_t j, const RTCRayHit& rh) const {
    const uint32_t S = ps.samplesPerPatch;
    const glm::vec3 hit(rh.ray.org_x + rh.ray.tfar * rh.ray.dir_x, rh.ray.org_y + rh.ray.tfar * rh.ray.dir_y,
                        rh.ray.org_z + rh.ray.tfar * rh.ray.dir_z);
    uint32_t best = 0;
    float bestDistance = INFINITY;
    for (uint32_t m = 0; m < S; ++m) {
      const glm::vec3 d = ps.samples[size_t(j) * S + m].position - hit;
      if (const float dd = glm::dot(d, d); dd < bestDistance) bestDistance = dd, best = m;
    }
    return j * S + best;
  }

  // Appends the counted row (count / R per patch hit, columns ascending) and clears the counts.
  static void emitRow(Scratch& sc, uint32_t R, RowBlock& out) {
    std::sort(sc.touched.begin(), sc.touched.end());
    for (uint32_t j : sc.touched) {
      out.column.push_back(j);
      out.value.push_back(float(double(sc.count[j]) / double(R)));
      sc.count[j] = 0;
    }
    out.rowLength.push_back(uint32_t(sc.touched.size()));
    sc.touched.clear();
  }

  // Fills one ray: origin o, unit direction d.
  static void setRay(RTCRayHit& rh, const glm::vec3& p, const glm::vec3& dir, uint32_t id) {
    rh.ray.org_x = p.x;
    rh.ray.org_y = p.y;
    rh.ray.org_z = p.z;
    rh.ray.tnear = 0;  // the origin is already off the surface; see the header
    rh.ray.dir_x = dir.x;
    rh.ray.dir_y = dir.y;
    rh.ray.dir_z = dir.z;
    rh.ray.time = 0;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xffffffffu;
    rh.ray.id = id;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  }

  // Traces the rays of render vertex v about its normal (vertex gather) and appends its row.
  void traceVertex(uint32_t v, uint32_t R, uint32_t seed, Scratch& sc, RowBlock& out) const {
    const scene::Vertex& vx = scene.vertices[v];
    glm::vec3 n = vx.normal;
    const float len = glm::length(n);
    n = len > 0 && std::isfinite(len) ? n / len : ps.patches[ps.vertexWeights[v].patch[0]].normal;
    glm::vec3 t, b;
    basis(n, t, b);
    const glm::vec3 a = glm::abs(vx.position);
    const float offset = std::max(1e-4f * ps.patchSize, 0x1p-18f * std::max(a.x, std::max(a.y, a.z)));
    // Also pulled into its first triangle (towards its centroid), off the triangle's edges: a
    // vertex on a corner or where a wall meets the floor lies in the plane of the neighbouring
    // face, and rays started there would slip past that face's edge.
    glm::vec3 origin = vx.position + offset * n;
    if (firstTriangle && (*firstTriangle)[v] != UINT32_MAX) {
      const uint32_t* idx = &scene.indices[3 * size_t((*firstTriangle)[v])];
      const glm::vec3 c = (scene.vertices[idx[0]].position + scene.vertices[idx[1]].position +
                           scene.vertices[idx[2]].position) / 3.0f;
      const glm::vec3 in = c - vx.position;
      const float d = glm::length(in);
      if (d > 0 && std::isfinite(d)) origin += in * (std::min(0.5f * d, std::max(1e-3f * ps.patchSize, offset)) / d);
    }
    const Seeds4D seeds(seed ^ 0x5f3759dfu, v);
    for (uint32_t first = 0; first < R; first += kBatch) {
      const uint32_t count = std::min(kBatch, R - first);
      for (uint32_t k = 0; k < count; ++k) {
        const glm::vec4 u = rayCoordinates(first + k, seeds);
        const glm::vec3 d = cosineHemisphere(glm::vec2(u.x, u.y));
        setRay(sc.rays[k], origin, d.x * t + d.y * b + d.z * n, k);
      }
      countHits(sc, count);
    }
    emitRow(sc, R, out);
  }

  // Traces the R rays of patch i and appends its sorted row to out.
  void tracePatch(uint32_t i, Scratch& sc, RowBlock& out) const {
    const Patch& patch = ps.patches[i];
    const uint32_t R = options.raysPerPatch;
    const float baseOffset = 1e-4f * ps.patchSize;

    // The patch's triangles and their area CDF.
    sc.tris.clear();
    sc.cdf.assign(1, 0.0f);
    double total = 0;
    for (uint32_t k = 0; k < patch.triangleCount; ++k) {
      uint32_t t = ps.triangles[patch.firstTriangle + k];
      const uint32_t* idx = &scene.indices[3 * size_t(t)];
      SampleTriangle st{};
      st.v0 = scene.vertices[idx[0]].position;
      st.e1 = scene.vertices[idx[1]].position - st.v0;
      st.e2 = scene.vertices[idx[2]].position - st.v0;
      glm::vec3 c = glm::cross(st.e1, st.e2);
      float len = glm::length(c);
      double area = 0;
      if (len > 0 && std::isfinite(len)) {
        area = 0.5 * len;
        st.n = c / len;
        if (glm::dot(st.n, patch.normal) < 0) st.n = -st.n;
        basis(st.n, st.t, st.b);
      }
      // The offset scales with the scene (patch size) but never falls below the float spacing
      // at the triangle's coordinates (2^-18 of them, about 32 ulps), so large coordinates with
      // small patches do not self-intersect; both terms scale with the scene.
      glm::vec3 far = glm::max(glm::abs(st.v0), glm::max(glm::abs(st.v0 + st.e1), glm::abs(st.v0 + st.e2)));
      st.offset = std::max(baseOffset, 0x1p-18f * std::max(far.x, std::max(far.y, far.z)));
      total += area;
      sc.tris.push_back(st);
      sc.cdf.push_back(float(total));
    }
    if (!(total > 0)) fail("patch " + std::to_string(i) + " has only zero-area triangles");
    for (float& c : sc.cdf) c = float(double(c) / total);
    sc.cdf.back() = 1.0f;
    const uint32_t nt = uint32_t(sc.tris.size());

    const Seeds4D seeds(options.seed, i);

    for (uint32_t first = 0; first < R; first += kBatch) {
      uint32_t n = std::min(kBatch, R - first);
      for (uint32_t k = 0; k < n; ++k) {
        uint32_t r = first + k;
        glm::vec4 u = rayCoordinates(r, seeds);
        glm::vec2 ud(u.x, u.y), up(u.z, u.w);
        // Stratified triangle choice: the first coordinate picks a triangle by area and is
        // stretched back to [0,1) inside it.
        uint32_t tri = 0;
        if (nt > 1) {
          tri = uint32_t(std::upper_bound(sc.cdf.begin() + 1, sc.cdf.end(), up.x) - (sc.cdf.begin() + 1));
          tri = std::min(tri, nt - 1);
          float lo = sc.cdf[tri], hi = sc.cdf[tri + 1];
          up.x = hi > lo ? std::clamp((up.x - lo) / (hi - lo), 0.0f, 0x1.fffffep-1f) : 0.0f;
        }
        const SampleTriangle& st = sc.tris[tri];
        float s = std::sqrt(up.x);
        float b1 = 1 - s, b2 = up.y * s;  // uniform in the triangle (area-preserving warp)
        glm::vec3 p = st.v0 + b1 * st.e1 + b2 * st.e2 + st.offset * st.n;
        glm::vec3 d = cosineHemisphere(ud);
        glm::vec3 dir = d.x * st.t + d.y * st.b + d.z * st.n;
        setRay(sc.rays[k], p, dir, k);
      }
      countHits(sc, n);
    }
    emitRow(sc, R, out);
  }
};

// The render mesh in Embree with each triangle's patch and side rule (kBackCounts) and the
// alpha test of MASK materials: what form-factor and vertex-gather rays hit.
struct RayScene {
  std::vector<uint32_t> hitInfo[2];
  MaskData mask;
  DevicePtr device;
  ScenePtr rtc;
  const std::vector<uint32_t>* hitInfoById[2] = {nullptr, nullptr};
};

void buildRayScene(const scene::Scene& renderScene, const PatchSet& patches, RayScene& out) {
  const size_t triangles = renderScene.indices.size() / 3;
  // Triangles of MASK materials go into a second geometry with the alpha-test filter, so the
  // (usually much larger) opaque geometry runs without a callback.
  std::vector<uint8_t> triMaterialFlags(triangles, 0);  // bit 0 double-sided, bit 1 masked
  std::vector<uint32_t> triMaterial(triangles, UINT32_MAX);
  for (const scene::Primitive& prim : renderScene.primitives) {
    const scene::Material& m = renderScene.materials[prim.material];
    uint8_t flags = uint8_t((m.doubleSided ? 1 : 0) | (m.alphaMode == scene::AlphaMode::Mask ? 2 : 0));
    for (uint32_t t = prim.firstIndex / 3; t < (prim.firstIndex + prim.indexCount) / 3; ++t) {
      triMaterialFlags[t] = flags;
      triMaterial[t] = prim.material;
    }
  }
  std::vector<uint32_t> geomTriangles[2];
  for (uint32_t t = 0; t < triangles; ++t) geomTriangles[(triMaterialFlags[t] & 2) ? 1 : 0].push_back(t);
  std::vector<uint32_t>* hitInfo = out.hitInfo;
  for (int g = 0; g < 2; ++g) {
    hitInfo[g].reserve(geomTriangles[g].size());
    for (uint32_t t : geomTriangles[g])
      hitInfo[g].push_back(patches.trianglePatch[t] | ((triMaterialFlags[t] & 1) ? kBackCounts : 0));
  }
  MaskData& mask = out.mask;
  for (const scene::Material& m : renderScene.materials) {
    MaskMaterial mm;
    mm.alphaFactor = m.baseColorFactor.a;
    mm.cutoff = m.alphaCutoff;
    if (m.baseColorTexture >= 0 && size_t(m.baseColorTexture) < renderScene.textures.size()) {
      const scene::Texture& tex = renderScene.textures[m.baseColorTexture];
      if (tex.width > 0 && tex.height > 0 && tex.rgba8.size() >= size_t(tex.width) * tex.height * 4)
        mm.texture = &tex;
    }
    mask.materials.push_back(mm);
  }
  for (uint32_t t : geomTriangles[1]) {
    MaskTriangle mt;
    for (int c = 0; c < 3; ++c) mt.uv[c] = renderScene.vertices[renderScene.indices[3 * size_t(t) + c]].uv;
    mt.material = triMaterial[t];
    mask.triangles.push_back(mt);
  }

  DevicePtr& device = out.device;
  device.reset(rtcNewDevice(nullptr));
  if (!device)
    fail("cannot create an Embree device (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  ScenePtr& rtc = out.rtc;
  rtc.reset(rtcNewScene(device.get()));
  // ROBUST: conservative traversal, so no ray slips through between the triangles of a closed
  // mesh (whose row sums must be 1). Without it 0.06 % fewer of Sponza's rays hit anything; it
  // costs about 20 % of the tracing time. HIGH quality traced about 10 % faster than MEDIUM.
  rtcSetSceneFlags(rtc.get(), RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(rtc.get(), RTC_BUILD_QUALITY_HIGH);
  const size_t vertexCount = renderScene.vertices.size();
  const std::vector<uint32_t>** hitInfoById = out.hitInfoById;
  for (unsigned g = 0; g < 2; ++g) {
    if (geomTriangles[g].empty()) continue;
    RTCGeometry geom = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!geom) {
      checkDevice(device.get(), "building the ray-tracing scene");
      fail("building the ray-tracing scene: Embree returned no geometry");
    }
    auto* pos = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertexCount));
    auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), geomTriangles[g].size()));
    if (!pos || !idx) {
      rtcReleaseGeometry(geom);
      checkDevice(device.get(), "building the ray-tracing scene");
      fail("building the ray-tracing scene: Embree returned no buffer");
    }
    for (size_t v = 0; v < vertexCount; ++v) {
      const glm::vec3& p = renderScene.vertices[v].position;
      pos[3 * v] = p.x, pos[3 * v + 1] = p.y, pos[3 * v + 2] = p.z;
    }
    for (size_t k = 0; k < geomTriangles[g].size(); ++k)
      for (int c = 0; c < 3; ++c) idx[3 * k + c] = renderScene.indices[3 * size_t(geomTriangles[g][k]) + c];
    if (g == 1) {
      rtcSetGeometryUserData(geom, &mask);
      rtcSetGeometryIntersectFilterFunction(geom, alphaFilter);
    }
    rtcCommitGeometry(geom);
    unsigned id = rtcAttachGeometry(rtc.get(), geom);
    rtcReleaseGeometry(geom);
    checkDevice(device.get(), "building the ray-tracing scene");
    if (id >= 2) fail("building the ray-tracing scene: unexpected Embree geometry ID " + std::to_string(id));
    hitInfoById[id] = &hitInfo[g];
  }
  // The BVH is built on one thread: Embree's parallel build may group triangles differently with
  // another thread count, which could change which of two equally near triangles a ray reports.
  // The build is a small part of the time (about 0.2 s for 250k triangles).
  tbb::task_arena(1).execute([&] {
    FlushDenormals ftz;
    rtcCommitScene(rtc.get());
  });
  checkDevice(device.get(), "building the ray-tracing scene");

}

// Rows 0..rows-1 traced in parallel blocks (at most ~256, one progress report each) by
// traceRow(row, scratch, block), concatenated in row order: the result does not depend on the
// thread count.
template <class TraceRow>
SparseMatrix traceRows(uint32_t rows, uint32_t cols, uint32_t countSize, unsigned jobs, const char* stage,
                       const Progress& progress, const TraceRow& traceRow) {
  const uint32_t blockCount = std::max<uint32_t>(1, std::min<uint32_t>(rows, 256));
  const uint32_t blockSize = std::max<uint32_t>(1, (rows + blockCount - 1) / blockCount);
  const uint32_t blocks = (rows + blockSize - 1) / blockSize;
  std::vector<RowBlock> out(blocks);
  std::atomic<uint32_t> rowsDone{0};
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    Scratch s;
    s.count.assign(countSize, 0);
    s.rays.resize(kBatch);
    return s;
  });
  unsigned threads = jobs ? jobs : unsigned(tbb::info::default_concurrency());
  tbb::task_arena arena(int(std::max(1u, threads)));
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<uint32_t>(0, blocks, 1),
        [&](const tbb::blocked_range<uint32_t>& range) {
          FlushDenormals ftz;
          Scratch& sc = scratch.local();
          for (uint32_t blk = range.begin(); blk != range.end(); ++blk) {
            RowBlock& block = out[blk];
            uint32_t first = blk * blockSize, last = std::min(rows, first + blockSize);
            block.rowLength.reserve(last - first);
            for (uint32_t i = first; i < last; ++i) {
              progress.throwIfCancelled();
              traceRow(i, sc, block);
            }
            uint32_t done = rowsDone.fetch_add(last - first) + (last - first);
            progress(stage, double(done) / double(rows));
          }
        },
        tbb::simple_partitioner());
  });
  // Concatenate the blocks in row order, freeing each as it is copied (peak about 2 nnz).
  SparseMatrix M;
  M.rows = rows;
  M.cols = cols;
  M.rowStart.assign(size_t(rows) + 1, 0);
  uint64_t nnz = 0;
  for (const RowBlock& b : out) nnz += b.value.size();
  M.column.reserve(nnz);
  M.value.reserve(nnz);
  uint32_t r = 0;
  for (RowBlock& b : out) {
    for (uint32_t len : b.rowLength) {
      M.rowStart[r + 1] = M.rowStart[r] + len;
      ++r;
    }
    M.column.insert(M.column.end(), b.column.begin(), b.column.end());
    M.value.insert(M.value.end(), b.value.begin(), b.value.end());
    b = RowBlock();
  }
  return M;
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
  return bake::rayCoordinates(ray, Seeds4D(seed, patch));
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
