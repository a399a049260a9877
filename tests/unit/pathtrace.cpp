// The reference path tracer (engine/pathtrace) against closed forms, on scenes built in code:
// the closed furnace box (Le / (1 - rho), and the geometric series for K bounces), error
// falling like 1/sqrt(spp), point / spot / directional / area light radiance, the alpha mask,
// back-face culling of camera rays, no double counting of area-light emitters, determinism
// over thread counts, full = direct + indirect, cancellation, and bad input.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include <glm/gtc/matrix_transform.hpp>

#include "engine/error.h"
#include "engine/pathtrace/path_tracer.h"
#include "engine/scene/scene.h"
#include "tests/support/direct_reference.h"
#include "tests/support/quad_scene.h"

using namespace bounce;
using pathtrace::PathTracer;
using pathtrace::PathTraceSettings;

namespace {

constexpr double kPi = 3.14159265358979323846;

using Builder = test::QuadScene;

// The inside of the cube [-1,1]^3: six inward-facing quads of one material.
scene::Scene furnaceBox(float rho, float le) {
  Builder b;
  const uint32_t m = b.material(glm::vec3(rho), glm::vec3(le));
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {-1.0f, 1.0f}) {
      glm::vec3 c(0), u(0), v(0);
      c[axis] = sign;
      u[(axis + 1) % 3] = 1;
      v[(axis + 2) % 3] = 1;
      if (sign > 0) u = -u;  // front (cross(u, v)) towards the centre
      b.quad(c, u, v, m);
    }
  return b.s;
}

camera::CameraPose lookFrom(glm::vec3 position, glm::vec3 forward, glm::vec3 up, float yfovDegrees) {
  camera::CameraPose pose;
  pose.position = position;
  pose.orientation = *camera::lookAlong(forward, up);
  pose.yfov = glm::radians(yfovDegrees);
  return pose;
}

PathTraceSettings settings(uint32_t w, uint32_t h, uint32_t spp, uint32_t bounces, uint64_t seed = 1) {
  PathTraceSettings s;
  s.width = w;
  s.height = h;
  s.spp = spp;
  s.maxBounces = bounces;
  s.seed = seed;
  return s;
}

struct Stats {
  double mean = 0, sd = 0, maxDev = 0, rmse = 0;
};
// Of one channel over all pixels, deviations measured from `expected`.
Stats stats(const image::ImageRGBA32F& img, int channel, double expected) {
  Stats st;
  const size_t n = img.pixelCount();
  for (size_t i = 0; i < n; ++i) st.mean += img.pixels[i * 4 + channel];
  st.mean /= double(n);
  for (size_t i = 0; i < n; ++i) {
    const double v = img.pixels[i * 4 + channel];
    st.sd += (v - st.mean) * (v - st.mean);
    st.rmse += (v - expected) * (v - expected);
    st.maxDev = std::max(st.maxDev, std::abs(v - expected));
  }
  st.sd = std::sqrt(st.sd / double(n - 1));
  st.rmse = std::sqrt(st.rmse / double(n));
  return st;
}

bool identical(const image::ImageRGBA32F& a, const image::ImageRGBA32F& b) {
  return a.width == b.width && a.height == b.height && a.pixels == b.pixels;
}

// The scene's first glTF camera as a pose.
camera::CameraPose sceneCamera(const scene::Scene& s) {
  camera::CameraPose cam;
  const scene::Camera& c = s.cameras.at(0);
  cam.position = c.position;
  cam.orientation = *camera::lookAlong(c.forward, c.up);
  cam.yfov = c.yfov;
  return cam;
}

// The ray of pixel (x, y) from the engine's own matrices: the pixel centre's NDC point
// unprojected through inverse(projection * view). Independent of the tracer's mapping.
struct Ray {
  glm::dvec3 o, d;
};
Ray engineRay(const camera::CameraPose& cam, uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
  const glm::dmat4 inv = glm::inverse(glm::dmat4(cam.projection(float(w) / float(h), 0.01f, 0.0f) * cam.view()));
  const glm::dvec4 ndc((x + 0.5) / w * 2 - 1, (y + 0.5) / h * 2 - 1, 0.5, 1);  // reverse-Z: depth 0.5 = 2 near
  const glm::dvec4 p = inv * ndc;
  const glm::dvec3 o = cam.position;
  return {o, glm::normalize(glm::dvec3(p) / p.w - o)};
}

// ---------------------------------------------------------------------------------------------

TEST(PathTraceFurnace, ClosedBoxConvergesToLeOverOneMinusRho) {
  for (float rho : {0.5f, 0.9f}) {
    const float le = 0.75f;
    const scene::Scene box = furnaceBox(rho, le);
    const PathTracer pt(box);
    const auto cam = lookFrom({0.1f, -0.05f, 0.2f}, {0.3f, 0.2f, -1}, {0, 1, 0}, 100);
    const auto r = pt.render(cam, {}, settings(16, 16, rho < 0.7f ? 256 : 512, 100000));
    const double expected = le / (1.0 - rho);
    for (int c = 0; c < 3; ++c) {
      const Stats st = stats(r.full, c, expected);
      // The pixels are independent estimates of one value: their spread measures the noise.
      const double sigmaMean = st.sd / std::sqrt(double(r.full.pixelCount()));
      EXPECT_LT(std::abs(st.mean - expected), 3 * sigmaMean + 1e-6) << "rho " << rho << " mean " << st.mean;
      EXPECT_LT(std::abs(st.mean - expected), 0.01 * expected) << "rho " << rho;
      EXPECT_LT(st.maxDev, 5 * st.sd) << "rho " << rho << ": an outlier pixel";
      EXPECT_LT(st.sd, 0.05 * expected) << "rho " << rho << ": per-pixel noise";
      std::printf("rho %.1f channel %d: mean %.5f (expected %.5f), pixel sd %.5f\n", rho, c, st.mean, expected, st.sd);
    }
    EXPECT_EQ(r.samples, rho < 0.7f ? 256u : 512u);
    EXPECT_EQ(r.droppedSamples, 0u);
  }
}

TEST(PathTraceFurnace, KBouncesGiveTheGeometricSeries) {
  const float rho = 0.5f, le = 1.0f;
  const scene::Scene box = furnaceBox(rho, le);
  const PathTracer pt(box);
  const auto cam = lookFrom({0, 0, 0}, {1, 0.3f, 0.2f}, {0, 1, 0}, 90);
  // Up to rrStart bounces nothing is random but the directions: every path of a closed box
  // collects exactly sum_{k<=K} rho^k Le.
  for (uint32_t k = 0; k <= 3; ++k) {
    const auto r = pt.render(cam, {}, settings(8, 8, 2, k));
    const double expected = le * (1 - std::pow(rho, k + 1)) / (1 - rho);
    const Stats st = stats(r.full, 1, expected);
    EXPECT_LT(st.maxDev, 1e-5) << "K = " << k;
    const Stats direct = stats(r.direct, 1, le);
    EXPECT_LT(direct.maxDev, 1e-6) << "K = " << k << ": direct = the emission seen";
  }
  // Past rrStart, Russian roulette makes it a (unbiased) estimate.
  for (uint32_t k : {6u, 12u}) {
    const auto r = pt.render(cam, {}, settings(16, 16, 128, k));
    const double expected = le * (1 - std::pow(rho, k + 1)) / (1 - rho);
    const Stats st = stats(r.full, 0, expected);
    EXPECT_LT(std::abs(st.mean - expected), 3 * st.sd / 16 + 1e-6) << "K = " << k << " mean " << st.mean;
    EXPECT_LT(std::abs(st.mean - expected), 0.01 * expected) << "K = " << k;
  }
}

TEST(PathTraceFurnace, ErrorFallsLikeOneOverSqrtSpp) {
  const float rho = 0.5f, le = 1.0f;
  const scene::Scene box = furnaceBox(rho, le);
  const PathTracer pt(box);
  const auto cam = lookFrom({0.2f, 0.1f, 0}, {0, 0, -1}, {0, 1, 0}, 80);
  const double expected = le / (1 - rho);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const uint32_t spps[] = {4, 16, 64, 256};
  for (uint32_t spp : spps) {
    const auto r = pt.render(cam, {}, settings(24, 24, spp, 100000, /*seed=*/spp));
    const double rmse = stats(r.full, 0, expected).rmse;
    const double x = std::log(double(spp)), y = std::log(rmse);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    std::printf("spp %3u: RMSE %.5f\n", spp, rmse);
  }
  const double n = 4, slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  std::printf("log-log slope %.3f\n", slope);
  EXPECT_NEAR(slope, -0.5, 0.1);
}

// A quad lit by a point light: radiance albedo / pi * I cos / d^2, exactly (no randomness
// in direct light from delta lights), on pixels mapped by the engine's own matrices.
TEST(PathTraceLights, PointLightOnQuadMatchesClosedForm) {
  Builder b;
  const glm::vec3 albedo(0.6f, 0.5f, 0.4f);
  b.quad({0, 0, 0}, {2, 0, 0}, {0, 2, 0}, b.material(albedo));  // z = 0, facing +z, |x|,|y| <= 2
  scene::Light l;
  l.type = scene::LightType::Point;
  l.position = {0.3f, -0.2f, 1.5f};
  l.color = {1, 0.5f, 0.25f};
  l.intensity = 10;
  const PathTracer pt(b.s);
  const auto cam = lookFrom({0.4f, -1.5f, 3}, {-0.1f, 0.4f, -1}, {0, 1, 0}, 60);
  const uint32_t W = 48, H = 32;  // not square: the aspect must come from the image size
  const auto r = pt.render(cam, {l}, settings(W, H, 1, 4));
  int onQuad = 0;
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const Ray ray = engineRay(cam, x, y, W, H);
      const double t = -ray.o.z / ray.d.z;
      const glm::dvec3 p = ray.o + t * ray.d;
      const float* px = r.full.at(x, y);
      if (t <= 0 || std::abs(p.x) > 2 || std::abs(p.y) > 2) {
        EXPECT_EQ(px[0], 0.0f) << x << "," << y;
        continue;
      }
      // Skip the pixels whose centre is within a hair of the quad's edge.
      if (std::abs(std::abs(p.x) - 2) < 1e-3 || std::abs(std::abs(p.y) - 2) < 1e-3) continue;
      ++onQuad;
      const glm::dvec3 toLight = glm::dvec3(l.position) - p;
      const double d2 = glm::dot(toLight, toLight), cosTheta = toLight.z / std::sqrt(d2);
      for (int c = 0; c < 3; ++c) {
        const double expected = albedo[c] / kPi * l.intensity * l.color[c] * cosTheta / d2;
        EXPECT_NEAR(px[c], expected, 1e-4 * expected) << "pixel " << x << "," << y << " channel " << c;
        EXPECT_EQ(r.indirect.at(x, y)[c], 0.0f) << "a lone plane cannot light itself";
      }
    }
  EXPECT_GT(onQuad, 600);
}

TEST(PathTraceLights, SpotWithRangeAndDirectionalFollowTheShaderFormulas) {
  Builder b;
  const glm::vec3 albedo(0.8f);
  b.quad({0, 0, 0}, {3, 0, 0}, {0, 3, 0}, b.material(albedo));
  scene::Light spot;
  spot.type = scene::LightType::Spot;
  spot.position = {0, 0, 2};
  spot.direction = {0.2f, 0, -1};
  spot.innerConeAngle = 0.3f;
  spot.outerConeAngle = 0.6f;
  spot.range = 3.5f;
  spot.intensity = 20;
  scene::Light sun;
  sun.type = scene::LightType::Directional;
  sun.direction = {0.3f, 0.4f, -1};
  sun.color = {1, 0.9f, 0.8f};
  sun.intensity = 2;
  const PathTracer pt(b.s);
  const auto cam = lookFrom({0, 0, 4}, {0, 0, -1}, {0, 1, 0}, 70);
  const uint32_t W = 40, H = 40;
  const auto r = pt.render(cam, {spot, sun}, settings(W, H, 1, 0));
  const glm::dvec3 sd = glm::normalize(glm::dvec3(spot.direction)), ld = glm::normalize(glm::dvec3(sun.direction));
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const Ray ray = engineRay(cam, x, y, W, H);
      const glm::dvec3 p = ray.o + (-ray.o.z / ray.d.z) * ray.d;
      if (std::abs(p.x) > 2.99 || std::abs(p.y) > 2.99) continue;
      const glm::dvec3 toLight = glm::dvec3(spot.position) - p;
      const double d = glm::length(toLight);
      const glm::dvec3 l = toLight / d;
      const double rr = d / spot.range, range = std::clamp(1 - rr * rr * rr * rr, 0.0, 1.0);
      const double cosOuter = std::cos(0.6), cosInner = std::cos(0.3);
      const double t = std::clamp((glm::dot(-l, sd) - cosOuter) / (cosInner - cosOuter), 0.0, 1.0);
      const double eSpot = spot.intensity * range / (d * d) * t * t * l.z;
      for (int c = 0; c < 3; ++c) {
        const double eSun = sun.intensity * sun.color[c] * std::max(0.0, -ld.z);
        const double expected = albedo[c] / kPi * (eSpot + eSun);
        EXPECT_NEAR(r.direct.at(x, y)[c], expected, 2e-4 * expected + 1e-7) << x << "," << y;
      }
    }
}

// A receiver under a small one-sided area light whose emitter quad is in the scene: next-event
// estimation against Lambert's polygon formula; the camera, above, looks through the emitter's
// culled back face; bounce rays reaching the emitter add nothing (no double counting). The same
// emitter as a plain emissive surface (no Light) must give the same radiance through bounces.
TEST(PathTraceLights, AreaLightMatchesPolygonIrradianceWithoutDoubleCounting) {
  Builder b;
  const glm::vec3 albedo(0.5f);
  const float le = 5.0f;
  b.quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, b.material(albedo));
  const glm::vec3 lc(0.1f, 0, 1), lu(0.25f, 0, 0), lv(0, -0.25f, 0);  // faces -z
  const uint32_t emitterMat = b.material(glm::vec3(0), glm::vec3(le));
  b.quad(lc, lu, lv, emitterMat, /*areaLight=*/true);
  scene::Light light;
  light.type = scene::LightType::Area;
  light.position = lc;
  light.extentU = lu;
  light.extentV = lv;
  light.direction = {0, 0, -1};
  light.intensity = le;
  const auto cam = lookFrom({0, 0, 2.5f}, {0, 0, -1}, {0, 1, 0}, 40);
  const uint32_t W = 32, H = 32;
  double sumRatio = 0, sumIndirectRatio = 0;
  int n = 0, throughEmitter = 0;
  {
    const PathTracer pt(b.s);
    const auto r = pt.render(cam, {light}, settings(W, H, 256, 8));
    scene::Scene asSurface = b.s;
    asSurface.primitives[1].areaLight = false;  // a plain emitter, reached by bounces only
    const PathTracer pt2(asSurface);
    const auto r2 = pt2.render(cam, {}, settings(W, H, 1024, 8, 7));
    for (uint32_t y = 0; y < H; ++y)
      for (uint32_t x = 0; x < W; ++x) {
        const Ray ray = engineRay(cam, x, y, W, H);
        const glm::dvec3 p = ray.o + (-ray.o.z / ray.d.z) * ray.d;
        if (std::abs(p.x) > 0.99 || std::abs(p.y) > 0.99) continue;
        const double expected = albedo.x / kPi * le * test::quadIrradiance(p, {0, 0, 1}, light);
        const double got = r.direct.at(x, y)[0];
        EXPECT_NEAR(got, expected, 0.08 * expected) << x << "," << y;
        EXPECT_EQ(r.indirect.at(x, y)[0], 0.0f) << "emitter reached by a bounce counted again";
        EXPECT_EQ(r2.direct.at(x, y)[0], 0.0f) << "a plain emitter is not a light";
        sumRatio += got / expected;
        sumIndirectRatio += r2.indirect.at(x, y)[0] / expected;
        ++n;
        if (std::abs(p.x - lc.x) < 0.2 && std::abs(p.y) < 0.2) ++throughEmitter;
      }
  }
  ASSERT_GT(n, 500);
  EXPECT_GT(throughEmitter, 20) << "the camera sees the receiver through the emitter's back";
  EXPECT_NEAR(sumRatio / n, 1.0, 0.005);
  EXPECT_NEAR(sumIndirectRatio / n, 1.0, 0.02) << "bounce sampling of the emitter vs its next-event estimate";
  std::printf("area light: mean NEE/analytic %.4f, bounce/analytic %.4f over %d pixels\n", sumRatio / n,
              sumIndirectRatio / n, n);
}

// An alpha-masked occluder (left half of its texture transparent) over a floor under an oblique
// sun: the camera sees the floor, and the opaque half's shadow on it, through the transparent
// half; the shadow is cast by the occluder's back face (single-sided materials cast both ways).
TEST(PathTraceLights, AlphaMaskIsTransparentToCameraAndShadowRays) {
  Builder b;
  const uint32_t floorMat = b.material(glm::vec3(0.5f));
  b.quad({0, 0, 0}, {2, 0, 0}, {0, 2, 0}, floorMat);
  scene::Texture tex;
  tex.name = "half";
  tex.width = 2;
  tex.height = 1;
  tex.rgba8 = {255, 255, 255, 0, 255, 255, 255, 255};  // texel 0 transparent, texel 1 opaque
  b.s.textures.push_back(tex);
  const uint32_t maskMat = b.material(glm::vec3(0.8f));
  b.s.materials[maskMat].baseColorTexture = 0;
  b.s.materials[maskMat].alphaMode = scene::AlphaMode::Mask;
  b.s.materials[maskMat].alphaCutoff = 0.5f;
  const glm::dvec3 oc(0, 0, 1), ou(0.8, 0, 0), ov(0, 0.8, 0);
  b.quad(oc, ou, ov, maskMat);
  scene::Light sun;
  sun.type = scene::LightType::Directional;
  sun.direction = {-1, 0, -1};  // shadows fall 1 unit towards -x
  sun.intensity = 2;
  const PathTracer pt(b.s);
  const auto cam = lookFrom({0.1f, 0, 4}, {0, 0, -1}, {0, 1, 0}, 50);
  const uint32_t W = 48, H = 48;
  const auto r = pt.render(cam, {sun}, settings(W, H, 1, 0));
  // Bilinear alpha along u over a 2-texel texture: transparent for u < 0.5. `clear`: far from
  // that edge and from the occluder's border.
  enum class At { Outside, Transparent, Opaque };
  auto occluderAt = [&](glm::dvec3 p, bool* clear) {
    const double u = (p.x - (oc.x - ou.x)) / (2 * ou.x), v = (p.y - (oc.y - ov.y)) / (2 * ov.y);
    *clear = std::abs(u - 0.5) > 0.05 && std::abs(u) > 0.02 && std::abs(u - 1) > 0.02 && std::abs(v) > 0.02 &&
             std::abs(v - 1) > 0.02;
    if (u < 0 || u > 1 || v < 0 || v > 1) return At::Outside;
    return u > 0.5 ? At::Opaque : At::Transparent;
  };
  const double cosSun = std::sqrt(0.5);
  int seenOccluder = 0, seenShadowThrough = 0, seenLitThrough = 0;
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const Ray ray = engineRay(cam, x, y, W, H);
      const glm::dvec3 atOccluder = ray.o + ((1 - ray.o.z) / ray.d.z) * ray.d;
      const glm::dvec3 atFloor = ray.o + (-ray.o.z / ray.d.z) * ray.d;
      bool clear1, clear2;
      const At seen = occluderAt(atOccluder, &clear1);
      const bool shadowed = occluderAt({atFloor.x + 1, atFloor.y, 1}, &clear2) == At::Opaque;
      if (!clear1 || !clear2 || std::abs(atFloor.x) > 1.98 || std::abs(atFloor.y) > 1.98) continue;
      double expected;
      if (seen == At::Opaque) {
        expected = 0.8 / kPi * 2 * cosSun;
        ++seenOccluder;
      } else {
        expected = shadowed ? 0.0 : 0.5 / kPi * 2 * cosSun;
        if (seen == At::Transparent) ++(shadowed ? seenShadowThrough : seenLitThrough);
      }
      EXPECT_NEAR(r.direct.at(x, y)[0], expected, 1e-5) << x << "," << y;
    }
  EXPECT_GT(seenOccluder, 50);
  EXPECT_GT(seenShadowThrough, 50) << "shadow of the opaque half seen through the transparent half";
  EXPECT_GT(seenLitThrough, 10) << "lit floor seen through the transparent half";
}

// Albedo = factor * bilinear texture colour, texels sRGB-decoded before filtering, REPEAT at
// the borders (the engine's _SRGB textures and LINEAR/REPEAT sampler at level 0), under a sun.
TEST(PathTraceLights, TexturedAlbedoIsBilinearInLinearColour) {
  Builder b;
  scene::Texture tex;
  tex.name = "4x2";
  tex.width = 4;
  tex.height = 2;
  tex.rgba8 = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 200, 100, 50, 255,
               30, 60, 90, 255, 255, 255, 255, 255, 10, 20, 30, 255, 128, 128, 128, 255};
  b.s.textures.push_back(tex);
  const glm::vec3 factor(0.9f, 0.8f, 0.7f);
  const uint32_t m = b.material(factor);
  b.s.materials[m].baseColorTexture = 0;
  // uv 0..2 across the quad: the texture repeats twice, so seams are crossed.
  b.quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, m);
  for (size_t i = 0; i < 4; ++i) b.s.vertices[i].uv *= 2.0f;
  scene::Light sun;
  sun.type = scene::LightType::Directional;
  sun.direction = {0, 0, -1};
  sun.intensity = 3;
  const PathTracer pt(b.s);
  const auto cam = lookFrom({0, 0, 2}, {0, 0, -1}, {0, 1, 0}, 55);
  const uint32_t W = 40, H = 40;
  const auto r = pt.render(cam, {sun}, settings(W, H, 1, 0));
  auto decode = [](int v) {
    const double c = v / 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
  };
  auto texel = [&](long x, long y, int c) {
    x = ((x % 4) + 4) % 4;
    y = ((y % 2) + 2) % 2;
    return decode(tex.rgba8[(y * 4 + x) * 4 + c]);
  };
  int checked = 0;
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const Ray ray = engineRay(cam, x, y, W, H);
      const glm::dvec3 p = ray.o + (-ray.o.z / ray.d.z) * ray.d;
      if (std::abs(p.x) > 0.999 || std::abs(p.y) > 0.999) continue;
      const double u = (p.x + 1), v = (p.y + 1);  // uv 0..2
      const double tx = u * 4 - 0.5, ty = v * 2 - 0.5, fx = std::floor(tx), fy = std::floor(ty);
      const double ax = tx - fx, ay = ty - fy;
      for (int c = 0; c < 3; ++c) {
        const double colour = (texel(long(fx), long(fy), c) * (1 - ax) + texel(long(fx) + 1, long(fy), c) * ax) * (1 - ay) +
                              (texel(long(fx), long(fy) + 1, c) * (1 - ax) + texel(long(fx) + 1, long(fy) + 1, c) * ax) * ay;
        const double expected = factor[c] * colour / kPi * 3;
        EXPECT_NEAR(r.direct.at(x, y)[c], expected, 2e-3 * expected + 1e-6) << x << "," << y << " channel " << c;
      }
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

// ---------------------------------------------------------------------------------------------

TEST(PathTraceImages, DeterministicForASeedWhateverTheThreadCount) {
  const scene::Scene cornell = scene::loadScene(scene::builtinCornellBoxPath());
  ASSERT_EQ(cornell.lights.size(), 1u);
  const PathTracer pt(cornell);
  const camera::CameraPose cam = sceneCamera(cornell);
  PathTraceSettings s = settings(40, 40, 6, 32, 42);
  s.jobs = 1;
  const auto one = pt.render(cam, cornell.lights, s);
  s.jobs = 2;
  const auto two = pt.render(cam, cornell.lights, s);
  EXPECT_TRUE(identical(one.full, two.full));
  EXPECT_TRUE(identical(one.direct, two.direct));
  EXPECT_TRUE(identical(one.indirect, two.indirect));
  s.seed = 43;
  const auto other = pt.render(cam, cornell.lights, s);
  EXPECT_FALSE(identical(one.full, other.full)) << "the seed must matter";
  s.jitter = true;
  const auto jittered1 = pt.render(cam, cornell.lights, s);
  s.jobs = 1;
  const auto jittered2 = pt.render(cam, cornell.lights, s);
  EXPECT_TRUE(identical(jittered1.full, jittered2.full));

  // full = direct + indirect, exactly, and the split is meaningful (both parts lit).
  double sumDirect = 0, sumIndirect = 0;
  for (size_t i = 0; i < one.full.pixels.size(); ++i) {
    if (i % 4 == 3) {
      EXPECT_EQ(one.full.pixels[i], 1.0f);
      continue;
    }
    ASSERT_EQ(one.full.pixels[i], one.direct.pixels[i] + one.indirect.pixels[i]) << "value " << i;
    ASSERT_TRUE(std::isfinite(one.full.pixels[i]));
    sumDirect += one.direct.pixels[i];
    sumIndirect += one.indirect.pixels[i];
  }
  EXPECT_GT(sumIndirect, 0.1 * sumDirect);
  EXPECT_LT(sumIndirect, sumDirect);
  EXPECT_EQ(one.samples, 6u);
  EXPECT_FALSE(one.cancelled);
  EXPECT_GT(one.rays, one.paths);
}

TEST(PathTraceImages, ContinuedRenderAndHalvesAreTheSameSamples) {
  const scene::Scene cornell = scene::loadScene(scene::builtinCornellBoxPath());
  const PathTracer pt(cornell);
  const camera::CameraPose cam = sceneCamera(cornell);
  PathTraceSettings s = settings(24, 24, 6, 32, 9);
  const auto whole = pt.render(cam, cornell.lights, s);
  s.spp = 2;
  const auto first = pt.render(cam, cornell.lights, s);
  s.firstSample = 2;
  s.spp = 4;
  const auto rest = pt.render(cam, cornell.lights, s);
  EXPECT_EQ(whole.halfSamples[0], 3u);
  EXPECT_EQ(whole.halfSamples[1], 3u);
  EXPECT_EQ(rest.halfSamples[0], 2u);
  double worst = 0, worstHalf = 0, differ = 0;
  for (size_t i = 0; i < whole.full.pixels.size(); ++i) {
    if (i % 4 == 3) continue;
    const double combined = (2.0 * first.full.pixels[i] + 4.0 * rest.full.pixels[i]) / 6.0;
    worst = std::max(worst, std::abs(combined - whole.full.pixels[i]) / std::max(1e-3, double(whole.full.pixels[i])));
    const double halves = 0.5 * (whole.halves[0].pixels[i] + whole.halves[1].pixels[i]);
    worstHalf = std::max(worstHalf, std::abs(halves - whole.full.pixels[i]) / std::max(1e-3, double(whole.full.pixels[i])));
    differ += std::abs(whole.halves[0].pixels[i] - whole.halves[1].pixels[i]);
  }
  EXPECT_LT(worst, 1e-5) << "samples 0-1 and 2-5 weighted are the 6-sample render";
  EXPECT_LT(worstHalf, 1e-5) << "the even and odd halves average to the full image";
  EXPECT_GT(differ, 1.0) << "the halves are independent samples";
}

// The irradiance queries against the closed furnace box and against Lambert's formula for an
// area light's direct irradiance.
TEST(PathTraceIrradiance, FurnaceAndAreaLightClosedForms) {
  const float rho = 0.5f, le = 1.0f;
  const scene::Scene box = furnaceBox(rho, le);
  const PathTracer pt(box);
  std::vector<PathTracer::IrradianceQuery> q = {{{0, -0.999f, 0}, {0, 1, 0}}, {{0.3f, 0.2f, 0.999f}, {0, 0, -1}}};
  PathTraceSettings s = settings(1, 1, 1, 100000);
  const auto r = pt.irradiance(q, {}, 20000, s);
  // The walls' radiance is Le / (1 - rho) (their emission counts: an emissive triangle that is
  // not a light reaches the point as indirect light), so E = pi Le / (1 - rho).
  const double expected = kPi * le / (1 - rho);
  for (size_t i = 0; i < q.size(); ++i) {
    EXPECT_NEAR(r.indirect[i].x, expected, 0.03 * expected) << i;
    EXPECT_EQ(r.direct[i].x, 0.0f);
  }
  EXPECT_THROW(pt.irradiance(q, {}, 0, s), Error);

  // A unit quad light 1 above a floor point, facing down: E = Lambert's polygon formula.
  Builder b;
  const uint32_t m = b.material(glm::vec3(0.0f), glm::vec3(0));
  b.quad({0, 0, 0}, {4, 0, 0}, {0, 0, -4}, m);  // the floor (front +y)
  scene::Scene s2 = b.s;
  scene::Light light;
  light.type = scene::LightType::Area;
  light.position = {0, 1, 0};
  light.direction = {0, -1, 0};
  light.extentU = {0.5f, 0, 0};
  light.extentV = {0, 0, 0.5f};
  light.color = glm::vec3(1);
  light.intensity = 1;
  const PathTracer pt2(s2);
  const auto d = pt2.irradiance({{{0, 0, 0}, {0, 1, 0}}}, {light}, 4096, s);
  const double lambert = test::quadIrradiance(glm::dvec3(0), glm::dvec3(0, 1, 0), light);
  EXPECT_NEAR(d.direct[0].x, lambert, 0.02 * lambert);
  EXPECT_EQ(d.indirect[0].x, 0.0f) << "a black floor and nothing else: no indirect light";
}

TEST(PathTraceImages, CancelKeepsTheCompletedPasses) {
  const scene::Scene box = furnaceBox(0.7f, 1.0f);
  const PathTracer pt(box);
  const auto cam = lookFrom({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90);
  // Cancelled between passes (from the progress callback, after pass 3).
  std::atomic<bool> cancel{false};
  int calls = 0;
  const auto partial = pt.render(cam, {}, settings(16, 16, 50, 64), [&](const pathtrace::PathTraceProgress& p) {
    ++calls;
    EXPECT_EQ(p.samplesTotal, 50u);
    EXPECT_EQ(p.samplesDone, uint32_t(calls));
    if (p.samplesDone == 3) cancel = true;
  }, &cancel);
  EXPECT_TRUE(partial.cancelled);
  EXPECT_EQ(partial.samples, 3u);
  EXPECT_EQ(calls, 3);
  const auto three = pt.render(cam, {}, settings(16, 16, 3, 64));
  EXPECT_TRUE(identical(partial.full, three.full)) << "the partial image is the first 3 passes";

  // Cancelled before it starts: no samples, black images of the right size.
  const auto none = pt.render(cam, {}, settings(8, 4, 10, 64), {}, &cancel);
  EXPECT_EQ(none.samples, 0u);
  EXPECT_TRUE(none.cancelled);
  ASSERT_EQ(none.full.pixelCount(), 32u);
  EXPECT_EQ(none.full.pixels[0], 0.0f);

  // Cancelled from another thread in the middle of a long render: it stops soon, drops the
  // pass in flight and keeps whole passes only.
  std::atomic<bool> stop{false};
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    stop = true;
  });
  const auto start = std::chrono::steady_clock::now();
  const auto cut = pt.render(cam, {}, settings(96, 96, 100000, 64), {}, &stop);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  t.join();
  EXPECT_TRUE(cut.cancelled);
  EXPECT_LT(seconds, 5.0);
  ASSERT_GT(cut.samples, 0u);
  EXPECT_TRUE(identical(cut.full, pt.render(cam, {}, settings(96, 96, cut.samples, 64)).full));
}

TEST(PathTraceImages, BadInputIsAnError) {
  const scene::Scene box = furnaceBox(0.5f, 1.0f);
  const PathTracer pt(box);
  const auto cam = lookFrom({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90);
  EXPECT_THROW(pt.render(cam, {}, settings(0, 8, 1, 1)), Error);
  EXPECT_THROW(pt.render(cam, {}, settings(8, 20000, 1, 1)), Error);
  EXPECT_THROW(pt.render(cam, {}, settings(8, 8, 0, 1)), Error);
  scene::Light bad;
  bad.type = scene::LightType::Spot;
  bad.direction = glm::vec3(0);
  EXPECT_THROW(pt.render(cam, {bad}, settings(8, 8, 1, 1)), Error);
  bad.type = scene::LightType::Point;
  bad.intensity = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(pt.render(cam, {bad}, settings(8, 8, 1, 1)), Error);
  camera::CameraPose wide = cam;
  wide.yfov = 3.5f;
  EXPECT_THROW(pt.render(wide, {}, settings(8, 8, 1, 1)), Error);
  scene::Scene broken = box;
  broken.indices[4] = 1000;
  EXPECT_THROW(PathTracer{broken}, Error);
}

}  // namespace
