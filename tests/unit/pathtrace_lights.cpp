// The reference path tracer (engine/pathtrace) against closed forms of direct light, on scenes
// built in code: point / spot / directional / area light radiance, the alpha mask, back-face
// culling of camera rays, no double counting of area-light emitters, textured albedo.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/direct_reference.h"
#include "tests/unit/pathtrace_fixture.h"

using namespace bounce;
using namespace bounce::pathtrace_test;

namespace {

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

}  // namespace
