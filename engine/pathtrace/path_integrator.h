#pragma once
// The path integrator (private to engine/pathtrace): paths traced a wavefront per bounce, with
// next-event estimation at every vertex, cosine-weighted bounces and Russian roulette, as
// path_tracer.h describes. render() starts camera paths, irradiance() paths from query points.
#include <embree3/rtcore.h>

#include <cstdint>
#include <vector>

#include "engine/pathtrace/light_sampling.h"
#include "engine/pathtrace/path_tracer.h"
#include "engine/pathtrace/sampling.h"
#include "engine/pathtrace/scene_bvh.h"

namespace bounce::pathtrace {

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
  // radiance each adds to the path (beta albedo / pi E_light) when unoccluded. In
  // light_sampling.cpp.
  void lightSamples(const PathTracer::Impl::Hit& h, uint32_t index, Path& path, Scratch& sc) const;

  // Traces the paths set up in sc.paths (camera rays) to the end; each path's radiance is left
  // in its direct and indirect fields.
  void trace(Scratch& sc, Counters& c) const;

  // Traces the shadow rays in sc.shadows and adds the radiance of those that reach their light.
  void occlude(Scratch& sc, Counters& c) const;

 private:
  // The rays of the active paths against the scene, into sc.hits.
  void intersect(Scratch& sc, Counters& c) const;
  // Shades the hit of path `index` and sets up its next ray; false when the path ends.
  bool advance(uint32_t index, const RTCRayHit& rh, Scratch& sc) const;
  // The bounce after hit h, with Russian roulette from rrStart on; false when the path ends.
  bool scatter(Path& path, const PathTracer::Impl::Hit& h) const;
};

}  // namespace bounce::pathtrace
