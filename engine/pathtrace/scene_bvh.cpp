#include "engine/pathtrace/scene_bvh.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/error.h"
#include "engine/pathtrace/textures.h"

namespace bounce::pathtrace {

void PathTracer::Impl::build() {
  const std::string source = scene.source.empty() ? std::string("scene") : scene.source.string();
  checkTriangles(source);
  prepareMaterials();
  computeTriangleNormals();
  buildBvh(source);
}

void PathTracer::Impl::checkTriangles(const std::string& source) const {
  if (scene.indices.size() % 3) throw Error(source + ": index count is not a multiple of 3");
  for (uint32_t i : scene.indices)
    if (i >= scene.vertices.size()) throw Error(source + ": vertex index " + std::to_string(i) + " out of range");
}

void PathTracer::Impl::prepareMaterials() {
  mips.resize(scene.textures.size());  // reserved: materials point into it
  for (const scene::Material& mat : scene.materials) {
    MaterialInfo mi;
    mi.factor = glm::vec3(mat.baseColorFactor);
    mi.alphaFactor = mat.baseColorFactor.a;
    if (mat.baseColorTexture >= 0 && size_t(mat.baseColorTexture) < scene.textures.size()) {
      const scene::Texture& t = scene.textures[mat.baseColorTexture];
      if (t.width > 0 && t.height > 0 && t.rgba8.size() >= size_t(t.width) * t.height * 4) {
        mi.texture = &t;
        mi.mips = &mips[size_t(mat.baseColorTexture)];
        if (mi.mips->empty()) mips[size_t(mat.baseColorTexture)] = mipChain(t);
      }
    }
    mi.emissive = mat.emissive;
    mi.mask = mat.alphaMode == scene::AlphaMode::Mask;
    mi.cutoff = mat.alphaCutoff;
    mi.doubleSided = mat.doubleSided;
    materials.push_back(mi);
  }
}

void PathTracer::Impl::computeTriangleNormals() {
  triangleNormal.resize(scene.triangleCount());
  for (size_t t = 0; t < scene.triangleCount(); ++t) {
    const glm::vec3 a = scene.vertices[scene.indices[3 * t]].position,
                    b = scene.vertices[scene.indices[3 * t + 1]].position,
                    c = scene.vertices[scene.indices[3 * t + 2]].position;
    const glm::vec3 n = glm::cross(b - a, c - a);
    const float len = glm::length(n);
    triangleNormal[t] = len > 0 && std::isfinite(len) ? n / len : glm::vec3(0, 0, 1);
  }
}

void PathTracer::Impl::buildBvh(const std::string& source) {
  device = rtcNewDevice(nullptr);
  if (!device)
    throw Error("cannot create an Embree device (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  rtc = rtcNewScene(device);
  // ROBUST: no traversal shortcuts that let rays slip through the shared edges of closed meshes.
  rtcSetSceneFlags(rtc, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(rtc, RTC_BUILD_QUALITY_HIGH);
  geoms.resize(scene.primitives.size());  // geometry user pointers point into it: no resizing later
  for (size_t p = 0; p < scene.primitives.size(); ++p) {
    const scene::Primitive& prim = scene.primitives[p];
    if (prim.indexCount == 0) continue;
    if (prim.firstIndex % 3 || prim.indexCount % 3 ||
        size_t(prim.firstIndex) + prim.indexCount > scene.indices.size())
      throw Error(source + ": primitive " + prim.name + ": index range outside the triangle list");
    if (prim.material >= scene.materials.size())
      throw Error(source + ": primitive " + prim.name + ": material " + std::to_string(prim.material) +
                  " out of range");
    const MaterialInfo& mat = materials[prim.material];
    Geom& g = geoms[p];
    g.impl = this;
    g.material = prim.material;
    g.firstTriangle = prim.firstIndex / 3;
    g.singleSided = !mat.doubleSided;
    g.areaLight = prim.areaLight;
    g.mask = mat.mask;

    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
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
    rtcAttachGeometryByID(rtc, geom, unsigned(p));
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(rtc);
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) throw Error(source + ": Embree BVH build failed (error " + std::to_string(int(e)) + ")");
}

glm::vec3 PathTracer::Impl::filteredColour(const MaterialInfo& m, glm::vec2 uv, float lod) {
  if (!(lod > 0) || !m.mips || m.mips->empty()) return textureColour(*m.texture, uv);
  lod = std::min(lod, float(m.mips->size()));
  const uint32_t l0 = uint32_t(lod);
  const float f = lod - float(l0);
  auto level = [&](uint32_t l) -> const scene::Texture& { return l == 0 ? *m.texture : (*m.mips)[l - 1]; };
  const glm::vec3 c0 = textureColour(level(l0), uv);
  if (f <= 0 || l0 >= m.mips->size()) return c0;
  return c0 * (1 - f) + textureColour(level(l0 + 1), uv) * f;
}

bool PathTracer::Impl::transparent(const Geom& g, uint32_t tri, float u, float v) const {
  const MaterialInfo& m = materials[g.material];
  float alpha = m.alphaFactor;
  if (m.texture) alpha *= textureAlpha(*m.texture, uvAt(tri, u, v));
  return alpha < m.cutoff;
}

void PathTracer::Impl::filter(const RTCFilterFunctionNArguments* args) {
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

PathTracer::Impl::Hit PathTracer::Impl::shade(const RTCRayHit& rh, const PixelDifferentials* pixel) const {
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

}  // namespace bounce::pathtrace
