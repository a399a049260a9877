#include "engine/pathtrace/path_integrator.h"

#include <algorithm>
#include <limits>

namespace bounce::pathtrace {

void Tracer::trace(Scratch& sc, Counters& c) const {
  sc.active.resize(sc.paths.size());
  for (uint32_t i = 0; i < sc.active.size(); ++i) sc.active[i] = i;
  while (!sc.active.empty()) {
    intersect(sc, c);
    sc.next.clear();
    sc.shadows.clear();
    sc.refs.clear();
    for (size_t k = 0; k < sc.active.size(); ++k)
      if (advance(sc.active[k], sc.hits[k], sc)) sc.next.push_back(sc.active[k]);
    occlude(sc, c);
    sc.active.swap(sc.next);
  }
}

void Tracer::intersect(Scratch& sc, Counters& c) const {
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
}

bool Tracer::advance(uint32_t index, const RTCRayHit& rh, Scratch& sc) const {
  Path& path = sc.paths[index];
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;  // no environment light
  // The rasteriser culls back faces of single-sided materials: a camera ray goes on past
  // them. Rare, so done here rather than in a filter every camera-ray hit would pay for.
  if (path.bounce == 0 && path.culled < 256 && impl.culledByRasteriser(rh)) {
    path.tnear = rh.ray.tfar + offset;
    ++path.culled;
    return true;
  }
  const PathTracer::Impl::PixelDifferentials pixel{path.dx, path.dy};
  const PathTracer::Impl::Hit h = impl.shade(rh, path.bounce == 0 && settings.textureFootprint ? &pixel : nullptr);
  if (path.bounce == 0) path.direct += h.emission;
  else if (!h.areaLight) path.indirect += path.beta * h.emission;  // area lights: counted by NEE
  if (!lights.empty() && h.albedo != glm::vec3(0)) lightSamples(h, index, path, sc);
  return path.bounce < settings.maxBounces && scatter(path, h);
}

bool Tracer::scatter(Path& path, const PathTracer::Impl::Hit& h) const {
  // Cosine-weighted bounce around the shading normal: the estimator's weight is the albedo.
  const glm::vec3 wi = cosineDirection(h.ns, path.rng);
  if (glm::dot(wi, h.ng) <= 0) return false;  // below the geometric surface
  path.beta *= h.albedo;
  const float maxBeta = std::max(path.beta.x, std::max(path.beta.y, path.beta.z));
  if (!(maxBeta > 0)) return false;
  if (path.bounce >= settings.rrStart) {  // the first rrStart bounces are always taken
    const float q = std::min(0.95f, maxBeta);
    if (path.rng.next() >= q) return false;
    path.beta /= q;
  }
  path.o = h.p + h.ng * offset;
  path.d = wi;
  path.tnear = 0;
  ++path.bounce;
  return true;
}

void Tracer::occlude(Scratch& sc, Counters& c) const {
  if (sc.shadows.empty()) return;
  TraceContext ctx;
  rtcInitIntersectContext(&ctx.rtc);
  ctx.kind = RayKind::Shadow;
  rtcOccluded1M(rtc, &ctx.rtc, sc.shadows.data(), unsigned(sc.shadows.size()), sizeof(RTCRay));
  c.rays += sc.shadows.size();
  for (size_t k = 0; k < sc.shadows.size(); ++k) {
    if (sc.shadows[k].tfar < 0) continue;  // -inf: occluded
    const ShadowRef& ref = sc.refs[k];
    (ref.direct ? sc.paths[ref.path].direct : sc.paths[ref.path].indirect) += ref.radiance;
    if (ref.direct) ++sc.paths[ref.path].shadowVisible;
  }
}

}  // namespace bounce::pathtrace
