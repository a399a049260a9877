#include "engine/bake/ray_tracer.h"

#include <cmath>
#include <limits>

#include "engine/bake/ray_sequence.h"

namespace bounce::bake::rays {

// Traces sc.rays[0..n) and counts their hits per patch (sc.count, sc.touched).
void Tracer::countHits(Scratch& sc, uint32_t n) const {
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
uint32_t Tracer::nearestSample(uint32_t j, const RTCRayHit& rh) const {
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
void Tracer::emitRow(Scratch& sc, uint32_t R, RowBlock& out) {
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
void Tracer::setRay(RTCRayHit& rh, const glm::vec3& p, const glm::vec3& dir, uint32_t id) {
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
void Tracer::traceVertex(uint32_t v, uint32_t R, uint32_t seed, Scratch& sc, RowBlock& out) const {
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
void Tracer::tracePatch(uint32_t i, Scratch& sc, RowBlock& out) const {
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

}  // namespace bounce::bake::rays
