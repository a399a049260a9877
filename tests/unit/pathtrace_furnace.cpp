// The reference path tracer (engine/pathtrace) against the closed furnace box: Le / (1 - rho),
// the geometric series for K bounces, error falling like 1/sqrt(spp); and its irradiance
// queries against the furnace and Lambert's formula for an area light.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/error.h"
#include "tests/support/direct_reference.h"
#include "tests/unit/pathtrace_fixture.h"

using namespace bounce;
using namespace bounce::pathtrace_test;

namespace {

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

}  // namespace
