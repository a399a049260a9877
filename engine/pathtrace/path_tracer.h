#pragma once
// The reference renderer: a progressive Embree 3 path tracer of the scene the engine renders,
// with the engine's camera, light model and materials, so that its direct-only image matches
// forward shading (up to shadow-map effects) and its indirect-only image is the ground truth
// the GI methods are measured against.
//
// What it computes (all radiometric quantities linear, scene units as the engine's):
//  - Materials: Lambertian, albedo = baseColorFactor.rgb * bilinear texture colour (texels
//    sRGB-decoded before filtering, REPEAT addressing) at the interpolated uv: for camera rays
//    trilinear over the mip chain at the pixel's footprint, like the forward pass's sampler
//    (PathTraceSettings::textureFootprint), at level 0 for bounce rays. Alpha tests (below)
//    always use level 0. MASK materials: texels with
//    baseColorFactor.a * texture alpha < alphaCutoff are transparent to every ray (the forward
//    pass discards them, the shadow maps test them the same way). BLEND is shaded as opaque,
//    as the engine does. Emission: Material::emissive (radiance), from the front face, or from
//    both faces of a double-sided material.
//  - Lights, exactly as shaders/direct_light.glsl: point and spot lights are radiant
//    intensities color * intensity with the glTF range falloff (1 - (d/range)^4, clamped) / d^2,
//    spots also times t^2 with t = clamp((cos - cosOuter) / max(cosInner - cosOuter, 1e-4));
//    directional lights are an irradiance color * intensity on a surface facing them; area
//    lights emit radiance color * intensity from the side `direction` points to. All light
//    sources are sampled by next-event estimation with shadow rays (area lights: one point
//    uniform on the parallelogram per light per vertex), so shadows are exact (soft for area
//    lights) where the engine's are shadow-mapped.
//  - Paths: cosine-weighted bounces, next-event estimation at every vertex, Russian roulette
//    (survival probability = largest throughput channel, at most 0.95) from bounce rrStart on,
//    at most maxBounces bounces after the first hit.
//  - Emission reached by a path: seen directly by a camera ray it counts (direct image). An area
//    light's emitter (Primitive::areaLight) reached by a bounce ray adds nothing - next-event
//    estimation already counted that light. Other emissive triangles reached by a bounce ray add
//    their emission (indirect image): they are not lights to the engine either, only radiosity
//    sources.
//  - Direct image: emission seen by the camera + next-event estimation at the first hit, i.e.
//    what forward shading computes without indirect light. Indirect image: everything else.
//    The full image is direct + indirect, pixel by pixel (float addition of the two images).
//
// Geometry rules (the rasteriser's, where a camera ray stands for it):
//  - Camera rays: through pixel centres (or jittered over the pixel with `jitter`), Vulkan's
//    convention (row 0 at the top), vertical field of view CameraPose::yfov, aspect
//    width / height, starting at the engine's near plane (1e-4 of the scene diagonal, measured
//    along the view axis as the projection clips). A camera ray meeting the back face of a
//    single-sided material passes through it: the forward pass culls back faces.
//  - Every other ray meets every face: back faces of single-sided materials cast shadows (as in
//    the shadow maps) and reflect light like the front (Lambertian on both sides, no emission).
//  - Shadow rays ignore area-light emitters (the engine's emitters cast no shadows; a shadow ray
//    towards a point on the quad must not stop at the quad). Other emissive triangles block
//    shadow rays - unlike the engine, whose shadow maps skip every emissive primitive - because
//    they are solid surfaces; scenes with such emitters differ there by design.
//  - Shading: the interpolated vertex normal (flipped to the side the ray arrived from) gives
//    the cosine terms; the geometric normal decides sides: a light or bounce direction below the
//    geometric surface contributes nothing. Rays leave a surface offset along the geometric
//    normal by 1e-5 of the scene's bounds diagonal.
//
// Speed: a pass runs over 16x16-pixel tiles on TBB threads (FTZ/DAZ set while tracing); the
// paths of a tile advance together, one bounce at a time, through Embree's ray-stream calls
// (rtcIntersect1M / rtcOccluded1M).
//
// Determinism: every (pixel, sample index) has its own random stream, hashed from the seed, the
// pixel and the sample index; a pass adds one sample to every pixel, each pixel's samples are
// summed in sample order (double precision). The images depend on the seed and the settings
// only, never on the number of threads or on the tiling.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "engine/camera/camera_pose.h"
#include "engine/image/image.h"
#include "engine/scene/scene.h"

namespace bounce::pathtrace {

struct PathTraceSettings {
  uint32_t width = 512, height = 512;
  uint32_t spp = 64;          // samples (paths) per pixel: the number of passes
  uint32_t maxBounces = 32;   // bounces after the first hit; 0: direct light only
  uint32_t rrStart = 3;       // Russian roulette from this bounce on
  uint64_t seed = 1;
  // Sample indices run firstSample .. firstSample + spp - 1: a render of samples 256..1023
  // continues one of 0..255 (the two images, weighted by their spp, are one 1024-spp render
  // up to float rounding).
  uint32_t firstSample = 0;
  uint32_t jobs = 0;          // threads; 0: all cores
  bool jitter = false;        // false: rays through pixel centres (the rasteriser's samples)
  // Camera-ray hits filter textures as the GPU does: trilinear between the mip levels of the
  // pixel's footprint (lambda = log2 of the longer uv step to the next pixel right or down, in
  // texels, found where those pixels' rays meet the hit triangle's plane), over the mip chain
  // engine/vk builds (2x2 box filter of linear colour). Without it (and at every later bounce)
  // textures are sampled bilinearly at level 0, which aliases where textures are minified.
  bool textureFootprint = true;
};

// The render so far, after each completed pass (from the calling thread).
struct PathTraceProgress {
  uint32_t samplesDone = 0, samplesTotal = 0;  // passes (samples per pixel)
  double seconds = 0;                          // since render() started
  uint64_t paths = 0, rays = 0;                // traced so far (rays: intersection + shadow)
};
using ProgressFn = std::function<void(const PathTraceProgress&)>;

struct PathTraceResult {
  image::ImageRGBA32F full, direct, indirect;  // linear radiance, alpha 1
  // Per pixel, the fraction of the first hit's next-event shadow rays (all lights pooled, all
  // samples) that reached their light, in R, G and B, alpha 1; where no shadow ray was cast
  // (background, surfaces facing away from every light) RGB 1 and alpha 0. Where shadows are:
  // tests use it to tell shadow boundaries from the rest of the image.
  image::ImageRGBA32F visibility;
  // The full image of the even-numbered and of the odd-numbered samples (absolute index
  // firstSample + pass), each the mean of its own samples (black where it has none): two
  // independent renders of half the samples, whose agreement measures the reference's noise.
  image::ImageRGBA32F halves[2];
  uint32_t halfSamples[2] = {0, 0};
  uint32_t samples = 0;   // samples per pixel in the images (completed passes)
  bool cancelled = false;  // stopped by the cancel flag before settings.spp
  double seconds = 0;
  uint64_t paths = 0, rays = 0;  // of the completed passes
  uint64_t droppedSamples = 0;   // non-finite path samples left out (should be 0)
  double samplesPerSecond() const { return seconds > 0 ? double(paths) / seconds : 0.0; }
};

class PathTracer {
 public:
  // Builds the Embree BVH of `scene`, which must outlive the PathTracer (its vertices, indices
  // and textures are used in place). Throws bounce::Error if Embree fails.
  explicit PathTracer(const scene::Scene& scene);
  ~PathTracer();
  PathTracer(const PathTracer&) = delete;
  PathTracer& operator=(const PathTracer&) = delete;

  // Renders `camera` under `lights` (usually camera::initialLights(scene), possibly moved).
  // Throws bounce::Error for an empty image, more than kMaxImageDimension pixels a side, spp 0
  // or a light with a non-finite or zero direction. `cancel` is checked between passes and
  // within them (per tile); a cancelled render returns the completed passes only (samples may
  // be 0: black images). Thread-safe: several renders may run at once.
  PathTraceResult render(const camera::CameraPose& camera, const std::vector<scene::Light>& lights,
                         const PathTraceSettings& settings, const ProgressFn& progress = {},
                         const std::atomic<bool>* cancel = nullptr) const;

  // Irradiance at points on surfaces (the ground truth of what the GI passes compute per
  // patch): for each query, `samples` cosine-weighted directions around its normal; direct is
  // the irradiance from the lights by next-event estimation with exact shadows (no emitter
  // reached by a ray counts), indirect is everything else reaching the point: pi times the
  // mean radiance of the paths the directions start (their next-event estimation, further
  // bounces, emissive triangles that are not area lights), as render()'s indirect image sees
  // it after a first hit. A direction or light below the query's plane adds nothing. Points
  // are offset along the normal by rayOffset(). Deterministic for (seed, query index, sample);
  // multi-threaded. Throws bounce::Error for samples 0 or a non-finite query. `cancel`: as
  // render() (the result then has cancelled set and zero irradiance).
  struct IrradianceQuery {
    glm::vec3 position{0};
    glm::vec3 normal{0, 1, 0};  // unit
  };
  struct IrradianceResult {
    std::vector<glm::vec3> direct, indirect;  // one per query
    bool cancelled = false;
    double seconds = 0;
  };
  IrradianceResult irradiance(const std::vector<IrradianceQuery>& queries, const std::vector<scene::Light>& lights,
                              uint32_t samples, const PathTraceSettings& settings, const ProgressFn& progress = {},
                              const std::atomic<bool>* cancel = nullptr) const;

  // The near plane camera rays start at (the engine's camera::nearPlane rule).
  float nearPlane() const { return nearPlane_; }
  // Ray offset from surfaces (1e-5 of the bounds diagonal).
  float rayOffset() const { return offset_; }

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  float nearPlane_ = 0, offset_ = 0;
};

}  // namespace bounce::pathtrace
