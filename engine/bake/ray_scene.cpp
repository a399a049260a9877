#include "engine/bake/ray_scene.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "engine/error.h"

namespace bounce::bake::rays {
namespace {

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

// Each triangle's hit info and the masked triangles' alpha-test data into `out`; returns the
// triangles of the two geometries: [0] opaque, [1] MASK materials. Triangles of MASK materials
// go into a second geometry with the alpha-test filter, so the (usually much larger) opaque
// geometry runs without a callback.
std::array<std::vector<uint32_t>, 2> classifyTriangles(const scene::Scene& renderScene, const PatchSet& patches,
                                                        RayScene& out) {
  const size_t triangles = renderScene.indices.size() / 3;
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
  std::array<std::vector<uint32_t>, 2> geomTriangles;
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
  return geomTriangles;
}

}  // namespace

void fail(const std::string& what) { throw Error("form factors: " + what); }

void checkDevice(RTCDevice device, const char* what) {
  RTCError e = rtcGetDeviceError(device);
  if (e == RTC_ERROR_NONE) return;
  if (e == RTC_ERROR_OUT_OF_MEMORY) fail(std::string(what) + ": Embree is out of memory");
  fail(std::string(what) + ": Embree error " + std::to_string(int(e)));
}

void buildRayScene(const scene::Scene& renderScene, const PatchSet& patches, RayScene& out) {
  const std::array<std::vector<uint32_t>, 2> geomTriangles = classifyTriangles(renderScene, patches, out);
  MaskData& mask = out.mask;
  std::vector<uint32_t>* hitInfo = out.hitInfo;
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

}  // namespace bounce::bake::rays
