#include "engine/pathtrace/path_tracer.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#define BOUNCE_HAVE_MXCSR 1
#endif

#include "engine/colour/srgb.h"
#include "engine/error.h"

namespace bounce::pathtrace {
namespace {

constexpr float kPi = 3.14159265358979323846f;
constexpr uint32_t kTile = 16;  // pixels per tile side: one TBB task

// Denormals flushed to zero (FTZ | DAZ) on this thread while it lives: Embree's advice.
struct FlushDenormals {
#ifdef BOUNCE_HAVE_MXCSR
  unsigned saved = _mm_getcsr();
  FlushDenormals() { _mm_setcsr(saved | 0x8040); }
  ~FlushDenormals() { _mm_setcsr(saved); }
#endif
};

// --- random numbers ----------------------------------------------------------------------
// SplitMix64's finaliser: a bijective 64-bit mix, good enough to key independent streams.
inline uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// One stream per (seed, pixel, sample): SplitMix64 from a hashed start, so a pixel's samples
// are the same whichever thread or tile renders them.
struct Rng {
  uint64_t state = 0;
  Rng() = default;
  Rng(uint64_t seed, uint64_t pixel, uint64_t sample)
      : state(mix64(mix64(mix64(seed + 0x243f6a8885a308d3ull) ^ pixel) + sample * 0x9e3779b97f4a7c15ull)) {}
  float next() {
    state += 0x9e3779b97f4a7c15ull;
    return float(mix64(state) >> 40) * 0x1p-24f;  // [0, 1)
  }
};

// --- textures ----------------------------------------------------------------------------
struct SrgbTable {
  float v[256];
  SrgbTable() {
    for (int i = 0; i < 256; ++i) v[i] = colour::srgbDecodeIec(float(i) / 255.0f);
  }
};
const SrgbTable& srgbTable() {
  static const SrgbTable table;
  return table;
}

// Bilinear footprint of uv on a REPEAT-addressed w x h texture (texel centres at (i + 0.5) / w),
// like Vulkan's LINEAR filter at level 0.
struct Footprint {
  size_t i00, i10, i01, i11;  // byte offsets of the 4 texels
  float ax, ay;
};
inline Footprint footprint(const scene::Texture& t, glm::vec2 uv) {
  if (!std::isfinite(uv.x)) uv.x = 0;
  if (!std::isfinite(uv.y)) uv.y = 0;
  const float fu = uv.x - std::floor(uv.x), fv = uv.y - std::floor(uv.y);  // [0, 1]
  const float x = fu * float(t.width) - 0.5f, y = fv * float(t.height) - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  // fu, fv in [0, 1] put floor(x) in [-1, w - 1]: wrapping needs no division.
  const int64_t w = t.width, h = t.height, ix = int64_t(fx), iy = int64_t(fy);
  const size_t x0 = size_t(ix < 0 ? w - 1 : ix), x1 = size_t(ix + 1 >= w ? 0 : ix + 1);
  const size_t y0 = size_t(iy < 0 ? h - 1 : iy), y1 = size_t(iy + 1 >= h ? 0 : iy + 1);
  return {(y0 * size_t(w) + x0) * 4, (y0 * size_t(w) + x1) * 4, (y1 * size_t(w) + x0) * 4,
          (y1 * size_t(w) + x1) * 4, x - fx, y - fy};
}

inline float bilerp(const Footprint& f, float a, float b, float c, float d) {
  return (a * (1 - f.ax) + b * f.ax) * (1 - f.ay) + (c * (1 - f.ax) + d * f.ax) * f.ay;
}

// Linear RGB (sRGB-decoded per texel, then filtered, as an _SRGB format does).
inline glm::vec3 textureColour(const scene::Texture& t, glm::vec2 uv) {
  const Footprint f = footprint(t, uv);
  const uint8_t* p = t.rgba8.data();
  const float* lut = srgbTable().v;
  glm::vec3 c;
  for (int k = 0; k < 3; ++k)
    c[k] = bilerp(f, lut[p[f.i00 + k]], lut[p[f.i10 + k]], lut[p[f.i01 + k]], lut[p[f.i11 + k]]);
  return c;
}

// The mip chain the GPU builds for a texture (engine/vk: each level a linear blit of the one
// above, w / 2 x h / 2 at least 1): 2x2 box filter of sRGB-decoded colour (alpha as is),
// re-encoded to 8 bits as the _SRGB format stores it. levels[0] is the texture itself.
std::vector<scene::Texture> mipChain(const scene::Texture& t) {
  std::vector<scene::Texture> levels;
  uint32_t count = 0;
  for (uint32_t w = t.width, h = t.height; w > 1 || h > 1; w = std::max(1u, w / 2), h = std::max(1u, h / 2))
    ++count;
  levels.reserve(count);
  const float* lut = srgbTable().v;
  const scene::Texture* above = &t;
  while (above->width > 1 || above->height > 1) {
    scene::Texture next;
    next.width = std::max(1u, above->width / 2);
    next.height = std::max(1u, above->height / 2);
    next.rgba8.resize(size_t(next.width) * next.height * 4);
    for (uint32_t y = 0; y < next.height; ++y)
      for (uint32_t x = 0; x < next.width; ++x) {
        const uint32_t x0 = std::min(2 * x, above->width - 1), x1 = std::min(2 * x + 1, above->width - 1);
        const uint32_t y0 = std::min(2 * y, above->height - 1), y1 = std::min(2 * y + 1, above->height - 1);
        const uint8_t* p[4] = {&above->rgba8[(size_t(y0) * above->width + x0) * 4],
                               &above->rgba8[(size_t(y0) * above->width + x1) * 4],
                               &above->rgba8[(size_t(y1) * above->width + x0) * 4],
                               &above->rgba8[(size_t(y1) * above->width + x1) * 4]};
        uint8_t* out = &next.rgba8[(size_t(y) * next.width + x) * 4];
        for (int k = 0; k < 3; ++k) {
          const float linear = 0.25f * (lut[p[0][k]] + lut[p[1][k]] + lut[p[2][k]] + lut[p[3][k]]);
          out[k] = uint8_t(std::lround(255.0f * std::clamp(colour::srgbEncodeIec(linear), 0.0f, 1.0f)));
        }
        out[3] = uint8_t((int(p[0][3]) + p[1][3] + p[2][3] + p[3][3] + 2) / 4);
      }
    levels.push_back(std::move(next));
    above = &levels.back();  // levels reserved below: the pointer stays valid
  }
  return levels;
}

inline float textureAlpha(const scene::Texture& t, glm::vec2 uv) {
  const Footprint f = footprint(t, uv);
  const uint8_t* p = t.rgba8.data();
  return bilerp(f, p[f.i00 + 3], p[f.i10 + 3], p[f.i01 + 3], p[f.i11 + 3]) * (1.0f / 255.0f);
}

// --- lights ------------------------------------------------------------------------------
struct LightInfo {
  scene::LightType type;
  glm::vec3 radiance;   // color * intensity
  glm::vec3 position;   // area: centre
  glm::vec3 direction;  // unit; area: emitting normal
  float range;
  float cosOuter, cosInner;
  glm::vec3 u, v;       // area half-edges
  float area;
};

inline float rangeFalloff(float d, float range) {
  if (range <= 0) return 1;
  const float r = d / range;
  return std::clamp(1.0f - r * r * r * r, 0.0f, 1.0f);
}

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::vector<LightInfo> prepareLights(const std::vector<scene::Light>& lights) {
  std::vector<LightInfo> out;
  for (size_t i = 0; i < lights.size(); ++i) {
    const scene::Light& l = lights[i];
    const std::string what = "light " + std::to_string(i) + " (" + l.name + ")";
    if (!finite(l.color) || !std::isfinite(l.intensity) || !finite(l.position) || !std::isfinite(l.range))
      throw Error(what + ": non-finite colour, intensity, position or range");
    LightInfo li{};
    li.type = l.type;
    li.radiance = l.color * l.intensity;
    li.position = l.position;
    li.range = l.range;
    li.cosOuter = std::cos(l.outerConeAngle);
    li.cosInner = std::cos(l.innerConeAngle);
    if (l.type != scene::LightType::Point) {
      const float len = glm::length(l.direction);
      if (!std::isfinite(len) || !(len > 0)) throw Error(what + ": its direction has zero length or is not finite");
      li.direction = l.direction / len;
    }
    if (l.type == scene::LightType::Area) {
      if (!finite(l.extentU) || !finite(l.extentV)) throw Error(what + ": non-finite extents");
      li.u = l.extentU;
      li.v = l.extentV;
      li.area = l.area();
      if (!(li.area > 0)) continue;  // a degenerate quad emits nothing
    }
    if (li.radiance == glm::vec3(0)) continue;
    out.push_back(li);
  }
  return out;
}

// --- ray kinds and the Embree filter -----------------------------------------------------
// Camera and bounce rays see the same surfaces (back-face culling of camera rays is done
// outside Embree); shadow rays ignore area-light emitters.
enum class RayKind { Path, Shadow };

struct TraceContext {
  RTCIntersectContext rtc;  // first member: Embree hands &rtc back to the filter
  RayKind kind;
};

struct MaterialInfo {
  glm::vec3 factor{1};
  float alphaFactor = 1;
  const scene::Texture* texture = nullptr;  // null: factor only
  const std::vector<scene::Texture>* mips = nullptr;  // the texture's levels 1, 2, ...
  glm::vec3 emissive{0};
  bool mask = false;
  float cutoff = 0.5f;
  bool doubleSided = false;
};

}  // namespace

struct PathTracer::Impl {
  // Per Embree geometry (one per scene primitive; geomID = primitive index).
  struct Geom {
    const Impl* impl = nullptr;
    uint32_t material = 0;
    uint32_t firstTriangle = 0;
    bool singleSided = false, areaLight = false, mask = false;
  };

  const scene::Scene& scene;
  RTCDevice device = nullptr;
  RTCScene rtc = nullptr;
  std::vector<Geom> geoms;
  std::vector<MaterialInfo> materials;
  std::vector<std::vector<scene::Texture>> mips;  // per scene texture: levels 1, 2, ...
  std::vector<glm::vec3> triangleNormal;  // unit geometric normal of the front (CCW) face

  explicit Impl(const scene::Scene& s) : scene(s) {}
  ~Impl() {
    if (rtc) rtcReleaseScene(rtc);
    if (device) rtcReleaseDevice(device);
  }

  glm::vec2 uvAt(uint32_t tri, float u, float v) const {
    const uint32_t* idx = &scene.indices[size_t(tri) * 3];
    return (1 - u - v) * scene.vertices[idx[0]].uv + u * scene.vertices[idx[1]].uv + v * scene.vertices[idx[2]].uv;
  }

  // Trilinear between the two mip levels around lod (<= 0: level 0 bilinear, the GPU's
  // magnification filter).
  static glm::vec3 filteredColour(const MaterialInfo& m, glm::vec2 uv, float lod) {
    if (!(lod > 0) || !m.mips || m.mips->empty()) return textureColour(*m.texture, uv);
    lod = std::min(lod, float(m.mips->size()));
    const uint32_t l0 = uint32_t(lod);
    const float f = lod - float(l0);
    auto level = [&](uint32_t l) -> const scene::Texture& { return l == 0 ? *m.texture : (*m.mips)[l - 1]; };
    const glm::vec3 c0 = textureColour(level(l0), uv);
    if (f <= 0 || l0 >= m.mips->size()) return c0;
    return c0 * (1 - f) + textureColour(level(l0 + 1), uv) * f;
  }

  // Alpha test of MASK materials, as the forward and shadow shaders do it.
  bool transparent(const Geom& g, uint32_t tri, float u, float v) const {
    const MaterialInfo& m = materials[g.material];
    float alpha = m.alphaFactor;
    if (m.texture) alpha *= textureAlpha(*m.texture, uvAt(tri, u, v));
    return alpha < m.cutoff;
  }

  static void filter(const RTCFilterFunctionNArguments* args) {
    const Geom& g = *static_cast<const Geom*>(args->geometryUserPtr);
    const RayKind kind = reinterpret_cast<const TraceContext*>(args->context)->kind;
    for (unsigned i = 0; i < args->N; ++i) {
      if (args->valid[i] != -1) continue;
      if (kind == RayKind::Shadow && g.areaLight) {  // the light itself: emitters cast no shadows
        args->valid[i] = 0;
        continue;
      }
      const uint32_t tri = g.firstTriangle + RTCHitN_primID(args->hit, args->N, i);
      if (g.mask &&
          g.impl->transparent(g, tri, RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i)))
        args->valid[i] = 0;
    }
  }

  // A back face of a single-sided material (what the forward pass culls).
  bool culledByRasteriser(const RTCRayHit& rh) const {
    const Geom& g = geoms[rh.hit.geomID];
    const glm::vec3 dir(rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z);
    return g.singleSided && glm::dot(triangleNormal[g.firstTriangle + rh.hit.primID], dir) >= 0;
  }

  struct Hit {
    glm::vec3 p;        // on the triangle (barycentric, not origin + t dir)
    glm::vec3 ng, ns;   // geometric and shading normal, both on the side the ray came from
    glm::vec3 albedo;
    glm::vec3 emission;  // towards the ray (0 from a single-sided material's back)
    bool areaLight;
  };

  // Screen-space texture footprint of a camera ray: the directions of the rays through the
  // next pixel to the right and below (null for other rays: level 0, as before).
  struct PixelDifferentials {
    glm::vec3 dx, dy;
  };

  Hit shade(const RTCRayHit& rh, const PixelDifferentials* pixel = nullptr) const {
    const Geom& g = geoms[rh.hit.geomID];
    const uint32_t tri = g.firstTriangle + rh.hit.primID;
    const uint32_t* idx = &scene.indices[size_t(tri) * 3];
    const scene::Vertex &a = scene.vertices[idx[0]], &b = scene.vertices[idx[1]], &c = scene.vertices[idx[2]];
    const float u = rh.hit.u, v = rh.hit.v, w = 1 - u - v;
    const glm::vec3 dir(rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z);
    Hit h;
    h.p = w * a.position + u * b.position + v * c.position;
    const glm::vec3 n = triangleNormal[tri];
    const bool front = glm::dot(n, dir) < 0;
    h.ng = front ? n : -n;
    glm::vec3 ns = w * a.normal + u * b.normal + v * c.normal;
    const float len = glm::length(ns);
    h.ns = len > 1e-20f && std::isfinite(len) ? (front ? ns : -ns) / len : h.ng;
    const MaterialInfo& m = materials[g.material];
    h.albedo = m.factor;
    if (m.texture) {
      const glm::vec2 uv = w * a.uv + u * b.uv + v * c.uv;
      float lod = 0;
      if (pixel) {
        // Like the GPU's implicit derivatives: the uv where the neighbouring pixels' rays meet
        // the triangle's plane, minus this one, in texels; lambda = log2 of the longer
        // (isotropic filtering, as the engine's sampler has no anisotropy).
        const glm::vec3 o(rh.ray.org_x, rh.ray.org_y, rh.ray.org_z);
        const glm::vec3 e1 = b.position - a.position, e2 = c.position - a.position;
        const float d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
        const float det = d00 * d11 - d01 * d01;
        auto uvAlong = [&](glm::vec3 d) {
          const float denom = glm::dot(d, n);
          if (!(std::abs(denom) > 1e-12f) || !(std::abs(det) > 0)) return uv;
          const glm::vec3 x = o + d * (glm::dot(h.p - o, n) / denom) - a.position;
          const float d20 = glm::dot(x, e1), d21 = glm::dot(x, e2);
          const float bv = (d11 * d20 - d01 * d21) / det, bw = (d00 * d21 - d01 * d20) / det;
          return (1 - bv - bw) * a.uv + bv * b.uv + bw * c.uv;
        };
        const glm::vec2 size(float(m.texture->width), float(m.texture->height));
        const float rho = std::max(glm::length((uvAlong(pixel->dx) - uv) * size),
                                   glm::length((uvAlong(pixel->dy) - uv) * size));
        if (std::isfinite(rho) && rho > 1) lod = std::log2(rho);
      }
      h.albedo *= filteredColour(m, uv, lod);
    }
    h.emission = front || m.doubleSided ? m.emissive : glm::vec3(0);
    h.areaLight = g.areaLight;
    return h;
  }
};

namespace {

inline void setRay(RTCRay& r, glm::vec3 o, glm::vec3 d, float tnear, float tfar) {
  r.org_x = o.x;
  r.org_y = o.y;
  r.org_z = o.z;
  r.tnear = tnear;
  r.dir_x = d.x;
  r.dir_y = d.y;
  r.dir_z = d.z;
  r.time = 0;
  r.tfar = tfar;
  r.mask = ~0u;
  r.id = 0;
  r.flags = 0;
}

// Frisvad-style orthonormal basis without branches on the sign (Duff et al. 2017).
inline void basis(glm::vec3 n, glm::vec3& t, glm::vec3& b) {
  const float s = std::copysign(1.0f, n.z);
  const float a = -1.0f / (s + n.z);
  const float bb = n.x * n.y * a;
  t = glm::vec3(1.0f + s * n.x * n.x * a, s * bb, -s * n.x);
  b = glm::vec3(bb, s + n.y * n.y * a, -n.y);
}

struct Counters {
  uint64_t rays = 0;
  uint64_t dropped = 0;
};

// The paths of one tile traced together, a wavefront per bounce: all their rays go to Embree
// in one stream call (rtcIntersect1M, then rtcOccluded1M for the shadow rays), which traces
// incoherent rays faster than one call per ray. Each path keeps its own random stream, so the
// result does not depend on how paths are grouped.
struct Tracer {
  const PathTracer::Impl& impl;
  RTCScene rtc;
  const std::vector<LightInfo>& lights;
  const PathTraceSettings& settings;
  float offset;

  struct Path {
    glm::vec3 o, d;
    float tnear;
    glm::vec3 beta;
    glm::vec3 direct, indirect;
    Rng rng;
    uint32_t bounce;
    uint32_t culled;  // back faces a camera ray passed through
    uint32_t shadowRays, shadowVisible;  // the first hit's next-event shadow rays, and those unoccluded
    glm::vec3 dx, dy;  // camera rays: the directions through the next pixel right and down
  };
  struct ShadowRef {
    uint32_t path;
    bool direct;
    glm::vec3 radiance;  // added to the path if the shadow ray reaches the light
  };
  struct Scratch {
    std::vector<Path> paths;
    std::vector<uint32_t> active, next;
    std::vector<RTCRayHit> hits;
    std::vector<RTCRay> shadows;
    std::vector<ShadowRef> refs;
  };

  // Shadow rays for next-event estimation at h (area lights: one sample each), with the
  // radiance each adds to the path (beta albedo / pi E_light) when unoccluded.
  void lightSamples(const PathTracer::Impl::Hit& h, uint32_t index, Path& path, Scratch& sc) const {
    const glm::vec3 origin = h.p + h.ng * offset;
    const glm::vec3 scale = path.beta * h.albedo * (1.0f / kPi);
    for (const LightInfo& l : lights) {
      glm::vec3 dir;
      float tfar, weight;  // weight: irradiance factor before the receiver's cosine
      if (l.type == scene::LightType::Directional) {
        dir = -l.direction;
        tfar = std::numeric_limits<float>::infinity();
        weight = 1;
      } else {
        glm::vec3 target = l.position;
        if (l.type == scene::LightType::Area) {
          const float s = path.rng.next() * 2 - 1, t = path.rng.next() * 2 - 1;
          target = l.position + s * l.u + t * l.v;
        }
        const glm::vec3 toLight = target - h.p;
        const float d2 = std::max(glm::dot(toLight, toLight), 1e-12f);
        const float d = std::sqrt(d2);
        dir = toLight / d;
        if (l.type == scene::LightType::Area) {
          const float cosLight = -glm::dot(l.direction, dir);  // one-sided emitter
          if (cosLight <= 0) continue;
          weight = cosLight * l.area / d2;
        } else {
          weight = rangeFalloff(d, l.range) / d2;
          if (l.type == scene::LightType::Spot) {
            const float cd = glm::dot(-dir, l.direction);
            const float t = std::clamp((cd - l.cosOuter) / std::max(l.cosInner - l.cosOuter, 1e-4f), 0.0f, 1.0f);
            weight *= t * t;
          }
        }
        tfar = glm::length(target - origin) - offset;
        if (!(tfar > 0)) tfar = 0;
      }
      const float cosSurface = glm::dot(h.ns, dir);
      if (cosSurface <= 0 || glm::dot(h.ng, dir) <= 0 || !(weight > 0)) continue;
      sc.shadows.emplace_back();
      setRay(sc.shadows.back(), origin, dir, 0.0f, tfar);
      sc.refs.push_back({index, path.bounce == 0, scale * l.radiance * (weight * cosSurface)});
      if (path.bounce == 0) ++path.shadowRays;
    }
  }

  // Traces the paths set up in sc.paths (camera rays) to the end; each path's radiance is left
  // in its direct and indirect fields.
  void trace(Scratch& sc, Counters& c) const {
    sc.active.resize(sc.paths.size());
    for (uint32_t i = 0; i < sc.active.size(); ++i) sc.active[i] = i;
    while (!sc.active.empty()) {
      const size_t n = sc.active.size();
      sc.hits.resize(n);
      for (size_t k = 0; k < n; ++k) {
        const Path& p = sc.paths[sc.active[k]];
        setRay(sc.hits[k].ray, p.o, p.d, p.tnear, std::numeric_limits<float>::infinity());
        sc.hits[k].hit.geomID = RTC_INVALID_GEOMETRY_ID;
        sc.hits[k].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      }
      TraceContext ctx;
      rtcInitIntersectContext(&ctx.rtc);
      ctx.kind = RayKind::Path;
      rtcIntersect1M(rtc, &ctx.rtc, sc.hits.data(), unsigned(n), sizeof(RTCRayHit));
      c.rays += n;

      sc.next.clear();
      sc.shadows.clear();
      sc.refs.clear();
      for (size_t k = 0; k < n; ++k) {
        const uint32_t index = sc.active[k];
        Path& path = sc.paths[index];
        const RTCRayHit& rh = sc.hits[k];
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;  // no environment light
        // The rasteriser culls back faces of single-sided materials: a camera ray goes on past
        // them. Rare, so done here rather than in a filter every camera-ray hit would pay for.
        if (path.bounce == 0 && path.culled < 256 && impl.culledByRasteriser(rh)) {
          path.tnear = rh.ray.tfar + offset;
          ++path.culled;
          sc.next.push_back(index);
          continue;
        }
        const PathTracer::Impl::PixelDifferentials pixel{path.dx, path.dy};
        const PathTracer::Impl::Hit h =
            impl.shade(rh, path.bounce == 0 && settings.textureFootprint ? &pixel : nullptr);
        if (path.bounce == 0) path.direct += h.emission;
        else if (!h.areaLight) path.indirect += path.beta * h.emission;  // area lights: counted by NEE
        if (!lights.empty() && h.albedo != glm::vec3(0)) lightSamples(h, index, path, sc);
        if (path.bounce >= settings.maxBounces) continue;
        // Cosine-weighted bounce around the shading normal: the estimator's weight is the albedo.
        const float u1 = path.rng.next(), u2 = path.rng.next();
        const float r = std::sqrt(u1), phi = 2 * kPi * u2;
        glm::vec3 t, b;
        basis(h.ns, t, b);
        const glm::vec3 wi =
            r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0f, 1 - u1)) * h.ns;
        if (glm::dot(wi, h.ng) <= 0) continue;  // below the geometric surface
        path.beta *= h.albedo;
        const float maxBeta = std::max(path.beta.x, std::max(path.beta.y, path.beta.z));
        if (!(maxBeta > 0)) continue;
        if (path.bounce >= settings.rrStart) {  // the first rrStart bounces are always taken
          const float q = std::min(0.95f, maxBeta);
          if (path.rng.next() >= q) continue;
          path.beta /= q;
        }
        path.o = h.p + h.ng * offset;
        path.d = wi;
        path.tnear = 0;
        ++path.bounce;
        sc.next.push_back(index);
      }

      if (!sc.shadows.empty()) {
        TraceContext sctx;
        rtcInitIntersectContext(&sctx.rtc);
        sctx.kind = RayKind::Shadow;
        rtcOccluded1M(rtc, &sctx.rtc, sc.shadows.data(), unsigned(sc.shadows.size()), sizeof(RTCRay));
        c.rays += sc.shadows.size();
        for (size_t k = 0; k < sc.shadows.size(); ++k) {
          if (sc.shadows[k].tfar < 0) continue;  // -inf: occluded
          const ShadowRef& ref = sc.refs[k];
          (ref.direct ? sc.paths[ref.path].direct : sc.paths[ref.path].indirect) += ref.radiance;
          if (ref.direct) ++sc.paths[ref.path].shadowVisible;
        }
      }
      sc.active.swap(sc.next);
    }
  }
};

}  // namespace

PathTracer::PathTracer(const scene::Scene& scene) : impl_(std::make_unique<Impl>(scene)) {
  Impl& m = *impl_;
  const float diag = scene.bounds.empty() ? 1.0f : scene.bounds.diagonal();
  nearPlane_ = std::max(1e-4f * diag, 1e-6f);
  offset_ = std::max(1e-5f * diag, 1e-7f);

  const std::string source = scene.source.empty() ? std::string("scene") : scene.source.string();
  if (scene.indices.size() % 3) throw Error(source + ": index count is not a multiple of 3");
  for (uint32_t i : scene.indices)
    if (i >= scene.vertices.size()) throw Error(source + ": vertex index " + std::to_string(i) + " out of range");

  m.mips.resize(scene.textures.size());  // reserved: materials point into it
  for (const scene::Material& mat : scene.materials) {
    MaterialInfo mi;
    mi.factor = glm::vec3(mat.baseColorFactor);
    mi.alphaFactor = mat.baseColorFactor.a;
    if (mat.baseColorTexture >= 0 && size_t(mat.baseColorTexture) < scene.textures.size()) {
      const scene::Texture& t = scene.textures[mat.baseColorTexture];
      if (t.width > 0 && t.height > 0 && t.rgba8.size() >= size_t(t.width) * t.height * 4) {
        mi.texture = &t;
        mi.mips = &m.mips[size_t(mat.baseColorTexture)];
        if (mi.mips->empty()) m.mips[size_t(mat.baseColorTexture)] = mipChain(t);
      }
    }
    mi.emissive = mat.emissive;
    mi.mask = mat.alphaMode == scene::AlphaMode::Mask;
    mi.cutoff = mat.alphaCutoff;
    mi.doubleSided = mat.doubleSided;
    m.materials.push_back(mi);
  }

  m.triangleNormal.resize(scene.triangleCount());
  for (size_t t = 0; t < scene.triangleCount(); ++t) {
    const glm::vec3 a = scene.vertices[scene.indices[3 * t]].position, b = scene.vertices[scene.indices[3 * t + 1]].position,
                    c = scene.vertices[scene.indices[3 * t + 2]].position;
    const glm::vec3 n = glm::cross(b - a, c - a);
    const float len = glm::length(n);
    m.triangleNormal[t] = len > 0 && std::isfinite(len) ? n / len : glm::vec3(0, 0, 1);
  }

  m.device = rtcNewDevice(nullptr);
  if (!m.device) throw Error("cannot create an Embree device (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  m.rtc = rtcNewScene(m.device);
  // ROBUST: no traversal shortcuts that let rays slip through the shared edges of closed meshes.
  rtcSetSceneFlags(m.rtc, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(m.rtc, RTC_BUILD_QUALITY_HIGH);
  m.geoms.resize(scene.primitives.size());  // geometry user pointers point into it: no resizing later
  for (size_t p = 0; p < scene.primitives.size(); ++p) {
    const scene::Primitive& prim = scene.primitives[p];
    if (prim.indexCount == 0) continue;
    if (prim.firstIndex % 3 || prim.indexCount % 3 || size_t(prim.firstIndex) + prim.indexCount > scene.indices.size())
      throw Error(source + ": primitive " + prim.name + ": index range outside the triangle list");
    if (prim.material >= scene.materials.size())
      throw Error(source + ": primitive " + prim.name + ": material " + std::to_string(prim.material) + " out of range");
    const MaterialInfo& mat = m.materials[prim.material];
    Impl::Geom& g = m.geoms[p];
    g.impl = &m;
    g.material = prim.material;
    g.firstTriangle = prim.firstIndex / 3;
    g.singleSided = !mat.doubleSided;
    g.areaLight = prim.areaLight;
    g.mask = mat.mask;

    RTCGeometry geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Vertices in place: Vertex is 32 bytes with the position first, so the 16-byte reads Embree
    // may do at the last position stay inside the vector.
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, scene.vertices.data(), 0,
                               sizeof(scene::Vertex), scene.vertices.size());
    auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(uint32_t), prim.indexCount / 3));
    if (!idx) {
      rtcReleaseGeometry(geom);
      throw Error("Embree: cannot allocate the index buffer of " + prim.name);
    }
    std::copy_n(scene.indices.begin() + prim.firstIndex, prim.indexCount, idx);
    rtcSetGeometryUserData(geom, &g);
    // Only where needed: a filter makes Embree stop at every candidate hit of the geometry.
    if (g.areaLight || g.mask) {
      rtcSetGeometryIntersectFilterFunction(geom, &Impl::filter);
      rtcSetGeometryOccludedFilterFunction(geom, &Impl::filter);
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(m.rtc, geom, unsigned(p));
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(m.rtc);
  const RTCError e = rtcGetDeviceError(m.device);
  if (e != RTC_ERROR_NONE) throw Error(source + ": Embree BVH build failed (error " + std::to_string(int(e)) + ")");
}

PathTracer::~PathTracer() = default;

PathTraceResult PathTracer::render(const camera::CameraPose& camera, const std::vector<scene::Light>& lightList,
                                   const PathTraceSettings& s, const ProgressFn& progress,
                                   const std::atomic<bool>* cancel) const {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  if (s.width == 0 || s.height == 0 || s.width > image::kMaxImageDimension || s.height > image::kMaxImageDimension)
    throw Error("path tracer: image size " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                " outside 1.." + std::to_string(image::kMaxImageDimension));
  if (s.spp == 0) throw Error("path tracer: spp must be at least 1");
  if (!(camera.yfov > 0 && camera.yfov < kPi) || !finite(camera.position) ||
      !std::isfinite(glm::length(camera.orientation)))
    throw Error("path tracer: camera with a non-finite pose or a field of view outside (0, pi)");
  const std::vector<LightInfo> lights = prepareLights(lightList);
  const Tracer tracer{*impl_, impl_->rtc, lights, s, offset_};

  const uint32_t W = s.width, H = s.height;
  const size_t pixels = size_t(W) * H;
  const uint32_t tilesX = (W + kTile - 1) / kTile, tilesY = (H + kTile - 1) / kTile;
  const size_t tiles = size_t(tilesX) * tilesY;
  std::vector<double> sum(pixels * 6, 0.0);  // direct rgb, indirect rgb
  std::vector<double> halfSum[2] = {std::vector<double>(pixels * 3, 0.0), std::vector<double>(pixels * 3, 0.0)};
  std::vector<float> pass(pixels * 6);       // the pass in flight: committed when it completes
  std::vector<uint32_t> shadowSum(pixels * 2, 0), shadowPass(pixels * 2);  // first-hit shadow rays, visible
  const float f = 1.0f / std::tan(0.5f * camera.yfov), aspect = float(W) / float(H);
  const glm::quat q = glm::normalize(camera.orientation);

  PathTraceResult result;
  tbb::task_arena arena(s.jobs == 0 ? tbb::task_arena::automatic : int(s.jobs));
  auto cancelled = [&] { return cancel && cancel->load(std::memory_order_relaxed); };
  for (uint32_t sample = 0; sample < s.spp; ++sample) {
    if (cancelled()) break;
    std::atomic<uint64_t> rays{0}, dropped{0};
    std::atomic<bool> aborted{false};
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, tiles, 1), [&](const tbb::blocked_range<size_t>& range) {
        const FlushDenormals ftz;
        Counters c;
        thread_local Tracer::Scratch sc;
        for (size_t tile = range.begin(); tile != range.end(); ++tile) {
          if (cancelled()) {
            aborted = true;
            break;
          }
          const uint32_t x0 = uint32_t(tile % tilesX) * kTile, y0 = uint32_t(tile / tilesX) * kTile;
          const uint32_t x1 = std::min(x0 + kTile, W), y1 = std::min(y0 + kTile, H);
          sc.paths.clear();
          for (uint32_t y = y0; y < y1; ++y)
            for (uint32_t x = x0; x < x1; ++x) {
              Tracer::Path p;
              p.rng = Rng(s.seed, size_t(y) * W + x, uint64_t(s.firstSample) + sample);
              float jx = 0.5f, jy = 0.5f;
              if (s.jitter) {
                jx = p.rng.next();
                jy = p.rng.next();
              }
              const float sx = (float(x) + jx) / float(W) * 2 - 1, sy = (float(y) + jy) / float(H) * 2 - 1;
              const glm::vec3 local(sx * aspect / f, -sy / f, -1.0f);  // inverse of CameraPose::projection
              const float len = glm::length(local);
              p.o = camera.position;
              p.d = q * (local / len);
              p.dx = q * glm::normalize(local + glm::vec3(2.0f / float(W) * aspect / f, 0, 0));
              p.dy = q * glm::normalize(local - glm::vec3(0, 2.0f / float(H) / f, 0));
              p.tnear = nearPlane_ * len;  // the near plane is a plane: farther off-axis
              p.beta = glm::vec3(1);
              p.direct = p.indirect = glm::vec3(0);
              p.bounce = p.culled = 0;
              p.shadowRays = p.shadowVisible = 0;
              sc.paths.push_back(p);
            }
          tracer.trace(sc, c);
          size_t i = 0;
          for (uint32_t y = y0; y < y1; ++y)
            for (uint32_t x = x0; x < x1; ++x, ++i) {
              glm::vec3 direct = sc.paths[i].direct, indirect = sc.paths[i].indirect;
              if (!finite(direct) || !finite(indirect)) {
                direct = indirect = glm::vec3(0);
                ++c.dropped;
              }
              shadowPass[(size_t(y) * W + x) * 2] = sc.paths[i].shadowRays;
              shadowPass[(size_t(y) * W + x) * 2 + 1] = sc.paths[i].shadowVisible;
              float* out = &pass[(size_t(y) * W + x) * 6];
              for (int k = 0; k < 3; ++k) {
                out[k] = direct[k];
                out[3 + k] = indirect[k];
              }
            }
        }
        rays += c.rays;
        dropped += c.dropped;
      });
    });
    if (aborted) break;  // a partial pass is dropped: every pixel keeps the same sample count
    for (size_t i = 0; i < pixels * 6; ++i) sum[i] += pass[i];
    const uint32_t parity = (s.firstSample + sample) & 1u;
    std::vector<double>& hs = halfSum[parity];
    for (size_t i = 0; i < pixels; ++i)
      for (int k = 0; k < 3; ++k) hs[i * 3 + k] += double(pass[i * 6 + k] + pass[i * 6 + 3 + k]);
    ++result.halfSamples[parity];
    for (size_t i = 0; i < pixels * 2; ++i) shadowSum[i] += shadowPass[i];
    ++result.samples;
    result.paths += pixels;
    result.rays += rays;
    result.droppedSamples += dropped;
    if (progress) {
      PathTraceProgress p;
      p.samplesDone = result.samples;
      p.samplesTotal = s.spp;
      p.seconds = std::chrono::duration<double>(Clock::now() - start).count();
      p.paths = result.paths;
      p.rays = result.rays;
      progress(p);
    }
  }
  result.cancelled = result.samples < s.spp;

  result.full = image::ImageRGBA32F(W, H);
  result.direct = image::ImageRGBA32F(W, H);
  result.indirect = image::ImageRGBA32F(W, H);
  result.visibility = image::ImageRGBA32F(W, H);
  for (int half = 0; half < 2; ++half) {
    result.halves[half] = image::ImageRGBA32F(W, H);
    const double hinv = result.halfSamples[half] ? 1.0 / double(result.halfSamples[half]) : 0.0;
    for (size_t i = 0; i < pixels; ++i) {
      for (int k = 0; k < 3; ++k) result.halves[half].pixels[i * 4 + k] = float(halfSum[half][i * 3 + k] * hinv);
      result.halves[half].pixels[i * 4 + 3] = 1.0f;
    }
  }
  const double inv = result.samples ? 1.0 / double(result.samples) : 0.0;
  for (size_t i = 0; i < pixels; ++i) {
    for (int k = 0; k < 3; ++k) {
      const float d = float(sum[i * 6 + k] * inv), ind = float(sum[i * 6 + 3 + k] * inv);
      result.direct.pixels[i * 4 + k] = d;
      result.indirect.pixels[i * 4 + k] = ind;
      result.full.pixels[i * 4 + k] = d + ind;
    }
    result.direct.pixels[i * 4 + 3] = result.indirect.pixels[i * 4 + 3] = result.full.pixels[i * 4 + 3] = 1.0f;
    const uint32_t cast = shadowSum[i * 2], visible = shadowSum[i * 2 + 1];
    const float v = cast ? float(double(visible) / double(cast)) : 1.0f;
    for (int k = 0; k < 3; ++k) result.visibility.pixels[i * 4 + k] = v;
    result.visibility.pixels[i * 4 + 3] = cast ? 1.0f : 0.0f;
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

PathTracer::IrradianceResult PathTracer::irradiance(const std::vector<IrradianceQuery>& queries,
                                                  const std::vector<scene::Light>& lightList, uint32_t samples,
                                                  const PathTraceSettings& s, const ProgressFn& progress,
                                                  const std::atomic<bool>* cancel) const {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  if (samples == 0) throw Error("path tracer: irradiance needs at least 1 sample per point");
  for (size_t i = 0; i < queries.size(); ++i)
    if (!finite(queries[i].position) || !finite(queries[i].normal) || !(glm::length(queries[i].normal) > 0))
      throw Error("path tracer: irradiance query " + std::to_string(i) + " has a non-finite position or normal");
  const std::vector<LightInfo> lights = prepareLights(lightList);
  const Tracer tracer{*impl_, impl_->rtc, lights, s, offset_};
  IrradianceResult result;
  result.direct.assign(queries.size(), glm::vec3(0));
  result.indirect.assign(queries.size(), glm::vec3(0));

  constexpr size_t kChunk = 32;  // queries per task
  const size_t chunks = (queries.size() + kChunk - 1) / kChunk;
  const size_t rounds = std::min<size_t>(chunks, 50);  // progress reports
  tbb::task_arena arena(s.jobs == 0 ? tbb::task_arena::automatic : int(s.jobs));
  auto cancelled = [&] { return cancel && cancel->load(std::memory_order_relaxed); };
  uint64_t paths = 0;
  for (size_t round = 0; round < rounds && !result.cancelled; ++round) {
    const size_t c0 = chunks * round / rounds, c1 = chunks * (round + 1) / rounds;
    std::atomic<bool> aborted{false};
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(c0, c1, 1), [&](const tbb::blocked_range<size_t>& range) {
        const FlushDenormals ftz;
        Counters c;
        thread_local Tracer::Scratch sc;
        for (size_t chunk = range.begin(); chunk != range.end(); ++chunk) {
          if (cancelled()) {
            aborted = true;
            break;
          }
          const size_t q0 = chunk * kChunk, q1 = std::min(q0 + kChunk, queries.size());
          sc.paths.clear();
          sc.shadows.clear();
          sc.refs.clear();
          for (size_t q = q0; q < q1; ++q) {
            const glm::vec3 n = glm::normalize(queries[q].normal);
            PathTracer::Impl::Hit h{};
            h.p = queries[q].position;
            h.ng = h.ns = n;
            h.albedo = glm::vec3(kPi);  // lightSamples' radiance times pi: irradiance
            for (uint32_t k = 0; k < samples; ++k) {
              Tracer::Path p{};
              p.rng = Rng(s.seed ^ 0x5bd1e995ull, q, k);
              p.beta = glm::vec3(1);
              p.bounce = 0;
              const uint32_t index = uint32_t(sc.paths.size());
              sc.paths.push_back(p);
              tracer.lightSamples(h, index, sc.paths.back(), sc);
              Tracer::Path& path = sc.paths.back();
              const float u1 = path.rng.next(), u2 = path.rng.next();
              const float r = std::sqrt(u1), phi = 2 * kPi * u2;
              glm::vec3 t, b;
              basis(n, t, b);
              path.d = r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0f, 1 - u1)) * n;
              path.o = h.p + n * offset_;
              path.tnear = 0;
              path.beta = glm::vec3(kPi);  // cosine-weighted: irradiance = pi * mean radiance
              path.bounce = 1;             // what the first hit sends back is indirect light
            }
          }
          if (!sc.shadows.empty()) {
            TraceContext sctx;
            rtcInitIntersectContext(&sctx.rtc);
            sctx.kind = RayKind::Shadow;
            rtcOccluded1M(impl_->rtc, &sctx.rtc, sc.shadows.data(), unsigned(sc.shadows.size()), sizeof(RTCRay));
            for (size_t k = 0; k < sc.shadows.size(); ++k)
              if (sc.shadows[k].tfar >= 0) sc.paths[sc.refs[k].path].direct += sc.refs[k].radiance;
          }
          tracer.trace(sc, c);
          for (size_t q = q0; q < q1; ++q) {
            glm::dvec3 d(0), ind(0);
            for (uint32_t k = 0; k < samples; ++k) {
              const Tracer::Path& p = sc.paths[(q - q0) * samples + k];
              if (!finite(p.direct) || !finite(p.indirect)) continue;
              d += glm::dvec3(p.direct);
              ind += glm::dvec3(p.indirect);
            }
            result.direct[q] = glm::vec3(d / double(samples));
            result.indirect[q] = glm::vec3(ind / double(samples));
          }
        }
      });
    });
    if (aborted) result.cancelled = true;
    paths += uint64_t(std::min(queries.size(), c1 * kChunk) - c0 * kChunk) * samples;
    if (progress && !result.cancelled) {
      PathTraceProgress p;
      p.samplesDone = uint32_t(round + 1);
      p.samplesTotal = uint32_t(rounds);
      p.seconds = std::chrono::duration<double>(Clock::now() - start).count();
      p.paths = paths;
      progress(p);
    }
  }
  if (result.cancelled) {
    std::fill(result.direct.begin(), result.direct.end(), glm::vec3(0));
    std::fill(result.indirect.begin(), result.indirect.end(), glm::vec3(0));
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace bounce::pathtrace
