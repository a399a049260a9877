// The image loop of the path tracer: passes of one sample per pixel over 16x16-pixel tiles,
// committed only when complete (so cancelling keeps every pixel at the same sample count),
// summed in double precision, then the images of path_tracer.h.
#include "engine/pathtrace/path_tracer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "engine/error.h"
#include "engine/pathtrace/light_sampling.h"
#include "engine/pathtrace/parallel_tasks.h"
#include "engine/pathtrace/path_integrator.h"
#include "engine/pathtrace/scene_bvh.h"

namespace bounce::pathtrace {
namespace {

using Clock = std::chrono::steady_clock;
constexpr uint32_t kTile = 16;  // pixels per tile side: one TBB task

void checkRenderInput(const camera::CameraPose& camera, const PathTraceSettings& s) {
  if (s.width == 0 || s.height == 0 || s.width > image::kMaxImageDimension || s.height > image::kMaxImageDimension)
    throw Error("path tracer: image size " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                " outside 1.." + std::to_string(image::kMaxImageDimension));
  if (s.spp == 0) throw Error("path tracer: spp must be at least 1");
  if (!(camera.yfov > 0 && camera.yfov < kPi) || !finite(camera.position) ||
      !std::isfinite(glm::length(camera.orientation)))
    throw Error("path tracer: camera with a non-finite pose or a field of view outside (0, pi)");
}

// Camera paths through the pixels of the image, as the engine's projection maps them.
struct CameraRays {
  const camera::CameraPose& camera;
  const PathTraceSettings& s;
  float nearPlane;
  float f = 1.0f / std::tan(0.5f * camera.yfov), aspect = float(s.width) / float(s.height);
  glm::quat q = glm::normalize(camera.orientation);

  Tracer::Path path(uint32_t x, uint32_t y, uint32_t sample) const {
    const uint32_t W = s.width, H = s.height;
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
    p.tnear = nearPlane * len;  // the near plane is a plane: farther off-axis
    p.beta = glm::vec3(1);
    p.direct = p.indirect = glm::vec3(0);
    p.bounce = p.culled = 0;
    p.shadowRays = p.shadowVisible = 0;
    return p;
  }
};

// The pass in flight and the sums of the completed passes, per pixel.
struct PassSums {
  explicit PassSums(size_t pixels)
      : pixels(pixels), pass(pixels * 6), shadowPass(pixels * 2), sum(pixels * 6, 0.0),
        halfSum{std::vector<double>(pixels * 3, 0.0), std::vector<double>(pixels * 3, 0.0)},
        shadowSum(pixels * 2, 0) {}

  size_t pixels;
  std::vector<float> pass;            // direct rgb, indirect rgb
  std::vector<uint32_t> shadowPass;   // first-hit shadow rays, visible
  std::vector<double> sum;            // direct rgb, indirect rgb
  std::vector<double> halfSum[2];     // full rgb of the even and of the odd samples
  std::vector<uint32_t> shadowSum;

  // A finished path's sample of `pixel` into the pass (a non-finite one as black, counted).
  void store(size_t pixel, const Tracer::Path& path, Counters& c) {
    glm::vec3 direct = path.direct, indirect = path.indirect;
    if (!finite(direct) || !finite(indirect)) {
      direct = indirect = glm::vec3(0);
      ++c.dropped;
    }
    shadowPass[pixel * 2] = path.shadowRays;
    shadowPass[pixel * 2 + 1] = path.shadowVisible;
    float* out = &pass[pixel * 6];
    for (int k = 0; k < 3; ++k) {
      out[k] = direct[k];
      out[3 + k] = indirect[k];
    }
  }

  // Adds the completed pass to the sums; parity: of its absolute sample index.
  void commit(uint32_t parity) {
    for (size_t i = 0; i < pixels * 6; ++i) sum[i] += pass[i];
    std::vector<double>& hs = halfSum[parity];
    for (size_t i = 0; i < pixels; ++i)
      for (int k = 0; k < 3; ++k) hs[i * 3 + k] += double(pass[i * 6 + k] + pass[i * 6 + 3 + k]);
    for (size_t i = 0; i < pixels * 2; ++i) shadowSum[i] += shadowPass[i];
  }
};

// The result's images from the sums of result.samples passes.
void finishImages(const PassSums& sums, uint32_t W, uint32_t H, PathTraceResult& result) {
  const size_t pixels = sums.pixels;
  result.full = image::ImageRGBA32F(W, H);
  result.direct = image::ImageRGBA32F(W, H);
  result.indirect = image::ImageRGBA32F(W, H);
  result.visibility = image::ImageRGBA32F(W, H);
  for (int half = 0; half < 2; ++half) {
    result.halves[half] = image::ImageRGBA32F(W, H);
    const double hinv = result.halfSamples[half] ? 1.0 / double(result.halfSamples[half]) : 0.0;
    for (size_t i = 0; i < pixels; ++i) {
      for (int k = 0; k < 3; ++k) result.halves[half].pixels[i * 4 + k] = float(sums.halfSum[half][i * 3 + k] * hinv);
      result.halves[half].pixels[i * 4 + 3] = 1.0f;
    }
  }
  const double inv = result.samples ? 1.0 / double(result.samples) : 0.0;
  for (size_t i = 0; i < pixels; ++i) {
    for (int k = 0; k < 3; ++k) {
      const float d = float(sums.sum[i * 6 + k] * inv), ind = float(sums.sum[i * 6 + 3 + k] * inv);
      result.direct.pixels[i * 4 + k] = d;
      result.indirect.pixels[i * 4 + k] = ind;
      result.full.pixels[i * 4 + k] = d + ind;
    }
    result.direct.pixels[i * 4 + 3] = result.indirect.pixels[i * 4 + 3] = result.full.pixels[i * 4 + 3] = 1.0f;
    const uint32_t cast = sums.shadowSum[i * 2], visible = sums.shadowSum[i * 2 + 1];
    const float v = cast ? float(double(visible) / double(cast)) : 1.0f;
    for (int k = 0; k < 3; ++k) result.visibility.pixels[i * 4 + k] = v;
    result.visibility.pixels[i * 4 + 3] = cast ? 1.0f : 0.0f;
  }
}

}  // namespace

PathTracer::PathTracer(const scene::Scene& scene) : impl_(std::make_unique<Impl>(scene)) {
  const float diag = scene.bounds.empty() ? 1.0f : scene.bounds.diagonal();
  nearPlane_ = std::max(1e-4f * diag, 1e-6f);
  offset_ = std::max(1e-5f * diag, 1e-7f);
  impl_->build();
}

PathTracer::~PathTracer() = default;

PathTraceResult PathTracer::render(const camera::CameraPose& camera, const std::vector<scene::Light>& lightList,
                                   const PathTraceSettings& s, const ProgressFn& progress,
                                   const std::atomic<bool>* cancel) const {
  const auto start = Clock::now();
  checkRenderInput(camera, s);
  const std::vector<LightInfo> lights = prepareLights(lightList);
  const Tracer tracer{*impl_, impl_->rtc, lights, s, offset_};
  const CameraRays rays{camera, s, nearPlane_};

  const uint32_t W = s.width, H = s.height;
  const size_t pixels = size_t(W) * H;
  const uint32_t tilesX = (W + kTile - 1) / kTile, tilesY = (H + kTile - 1) / kTile;
  PassSums sums(pixels);
  PathTraceResult result;
  tbb::task_arena arena(s.jobs == 0 ? tbb::task_arena::automatic : int(s.jobs));
  for (uint32_t sample = 0; sample < s.spp; ++sample) {
    if (cancelRequested(cancel)) break;
    Counters passCounters;
    const bool complete = runTasks(arena, 0, size_t(tilesX) * tilesY, cancel, passCounters,
                                   [&](size_t tile, Tracer::Scratch& sc, Counters& c) {
      const uint32_t x0 = uint32_t(tile % tilesX) * kTile, y0 = uint32_t(tile / tilesX) * kTile;
      const uint32_t x1 = std::min(x0 + kTile, W), y1 = std::min(y0 + kTile, H);
      sc.paths.clear();
      for (uint32_t y = y0; y < y1; ++y)
        for (uint32_t x = x0; x < x1; ++x) sc.paths.push_back(rays.path(x, y, sample));
      tracer.trace(sc, c);
      size_t i = 0;
      for (uint32_t y = y0; y < y1; ++y)
        for (uint32_t x = x0; x < x1; ++x, ++i) sums.store(size_t(y) * W + x, sc.paths[i], c);
    });
    if (!complete) break;  // a partial pass is dropped: every pixel keeps the same sample count
    const uint32_t parity = (s.firstSample + sample) & 1u;
    sums.commit(parity);
    ++result.halfSamples[parity];
    ++result.samples;
    result.paths += pixels;
    result.rays += passCounters.rays;
    result.droppedSamples += passCounters.dropped;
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
  finishImages(sums, W, H, result);
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace bounce::pathtrace
