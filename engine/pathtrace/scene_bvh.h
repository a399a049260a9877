#pragma once
// The scene as the path tracer traces it (private to engine/pathtrace): the Embree BVH of its
// triangles (one geometry per primitive, vertices shared in place), the materials reduced to
// what shading needs, the textures' mip chains, the filter that makes alpha-masked texels and,
// for shadow rays, area-light emitters transparent, and the shading of a hit.
#include <embree3/rtcore.h>

#include <cstdint>
#include <string>
#include <vector>

#include "engine/pathtrace/path_tracer.h"
#include "engine/scene/scene.h"

namespace bounce::pathtrace {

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

  // Checks the scene's triangle list and builds everything above. Throws bounce::Error naming
  // the scene for bad indices or materials, or when Embree fails. Called once, after the
  // constructor, so that ~Impl releases what a failed build made.
  void build();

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

  Hit shade(const RTCRayHit& rh, const PixelDifferentials* pixel = nullptr) const;

  // A back face of a single-sided material (what the forward pass culls).
  bool culledByRasteriser(const RTCRayHit& rh) const {
    const Geom& g = geoms[rh.hit.geomID];
    const glm::vec3 dir(rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z);
    return g.singleSided && glm::dot(triangleNormal[g.firstTriangle + rh.hit.primID], dir) >= 0;
  }

 private:
  void checkTriangles(const std::string& source) const;
  void prepareMaterials();
  void computeTriangleNormals();
  void buildBvh(const std::string& source);

  glm::vec2 uvAt(uint32_t tri, float u, float v) const {
    const uint32_t* idx = &scene.indices[size_t(tri) * 3];
    return (1 - u - v) * scene.vertices[idx[0]].uv + u * scene.vertices[idx[1]].uv + v * scene.vertices[idx[2]].uv;
  }

  // Trilinear between the two mip levels around lod (<= 0: level 0 bilinear, the GPU's
  // magnification filter).
  static glm::vec3 filteredColour(const MaterialInfo& m, glm::vec2 uv, float lod);

  // Alpha test of MASK materials, as the forward and shadow shaders do it.
  bool transparent(const Geom& g, uint32_t tri, float u, float v) const;

  static void filter(const RTCFilterFunctionNArguments* args);
};

}  // namespace bounce::pathtrace
