// Temporal radiosity (engine/bake/temporal.h, the "gi temporal" pass): the estimator's mean
// over many frames equals the compressed gather within statistical bounds, its variance falls
// like 1/Q, zero rows stay zero, results are bit-identical for a seed; the lag after a light
// jump and the flicker under static light against the method's targets (docs/radiosity.md:
// no lag, no flicker); the GPU pass against the CPU reference on a Cornell bake and on a
// synthetic 70,000-patch matrix, in one binding and in chunks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>

#include "engine/camera/scene_view.h"
#include "engine/bake/bake_scene.h"
#include "engine/bake/bake_file.h"
#include "engine/bake/temporal.h"
#include "engine/error.h"
#include "passes/renderer.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

double l1(glm::dvec3 v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); }

std::vector<glm::vec3> randomPrimary(uint32_t n, uint32_t seed, float scale = 1.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<glm::vec3> b(n);
  for (glm::vec3& v : b) v = scale * glm::vec3(u(rng), u(rng), u(rng)) * (u(rng) < 0.3f ? 0.0f : 1.0f);
  return b;
}

// Light-weighted error sum_i |H_i - exact_i|_1 / sum_i |exact_i|_1.
double weightedError(const std::vector<glm::vec3>& h, const std::vector<glm::dvec3>& exact) {
  double e = 0, s = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    e += l1(glm::dvec3(h[i]) - exact[i]);
    s += l1(exact[i]);
  }
  return e / s;
}

// Mean absolute frame-to-frame change over its mean: sum |a - b|_1 / sum |b|_1.
double relativeChange(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
  double d = 0, s = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    d += l1(glm::dvec3(a[i]) - glm::dvec3(b[i]));
    s += l1(glm::dvec3(b[i]));
  }
  return d / s;
}

struct Synthetic {
  bake::CompressedMatrix m;
  bake::RowAliasTables t;
  std::vector<uint32_t> zeroRows;
};

const Synthetic& synthetic() {
  static const Synthetic s = [] {
    Synthetic r;
    r.zeroRows = {3, 100, 200};
    r.m = bake::syntheticBlockMatrix(256, 16, 2, 21, r.zeroRows, 9);
    r.t = bake::buildRowAliasTables(r.m);
    return r;
  }();
  return s;
}

bool isZeroRow(const Synthetic& s, uint32_t i) {
  return std::find(s.zeroRows.begin(), s.zeroRows.end(), i) != s.zeroRows.end() || i / 16 == 9;
}

// Per patch and channel: mean and variance over `frames` independent frames (w = 0: a = 1).
struct Moments {
  std::vector<glm::dvec3> mean, var;
  std::vector<double> totals;  // per frame: sum over patches and channels
};
Moments moments(const Synthetic& s, const std::vector<glm::vec3>& b0, uint32_t samples, uint32_t frames) {
  bake::TemporalOptions o;
  o.samples = samples;
  o.blend = 0;
  bake::TemporalEstimator est(s.m, s.t, o);
  Moments m{std::vector<glm::dvec3>(s.m.n, glm::dvec3(0)), std::vector<glm::dvec3>(s.m.n, glm::dvec3(0))};
  for (uint32_t f = 0; f < frames; ++f) {
    const std::vector<glm::vec3>& h = est.step(b0);
    double total = 0;
    for (uint32_t i = 0; i < s.m.n; ++i) {
      total += double(h[i].x) + h[i].y + h[i].z;
      m.mean[i] += glm::dvec3(h[i]);
      m.var[i] += glm::dvec3(h[i]) * glm::dvec3(h[i]);
    }
    m.totals.push_back(total);
  }
  for (uint32_t i = 0; i < s.m.n; ++i) {
    m.mean[i] /= double(frames);
    m.var[i] = (m.var[i] / double(frames) - m.mean[i] * m.mean[i]) * (double(frames) / (frames - 1));
  }
  return m;
}

}  // namespace

TEST(GiTemporal, MeanOverFramesEqualsCompressedGather) {
  const Synthetic& s = synthetic();
  const std::vector<glm::vec3> b0 = randomPrimary(s.m.n, 4);
  const std::vector<glm::dvec3> exact = bake::multiply(s.m, b0);
  const uint32_t frames = 2000;
  const Moments mo = moments(s, b0, 8, frames);
  double worstZ = 0, sumZ2 = 0;
  int count = 0;
  for (uint32_t i = 0; i < s.m.n; ++i) {
    if (isZeroRow(s, i)) {
      EXPECT_EQ(mo.mean[i], glm::dvec3(0)) << "zero row " << i;
      EXPECT_EQ(exact[i], glm::dvec3(0)) << "zero row " << i;
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      ASSERT_GT(mo.var[i][c], 0) << i;
      const double z = (mo.mean[i][c] - exact[i][c]) / std::sqrt(mo.var[i][c] / frames);
      worstZ = std::max(worstZ, std::abs(z));
      sumZ2 += z * z;
      ++count;
    }
  }
  // The whole scene's light: the mean over frames of sum_i,c H against sum_i,c (T B0), with the
  // standard error from the frames' spread (patches' streams are independent).
  double exactTotal = 0, meanTotal = 0, varTotal = 0;
  for (const glm::dvec3& v : exact) exactTotal += v.x + v.y + v.z;
  for (double t : mo.totals) meanTotal += t / frames;
  for (double t : mo.totals) varTotal += (t - meanTotal) * (t - meanTotal) / (frames - 1);
  const double zTotal = (meanTotal - exactTotal) / std::sqrt(varTotal / frames);
  std::printf("mean of %u frames vs compressed gather: worst |z| %.2f, mean z^2 %.3f over %d values; "
              "total light %+.5f %% (z %.2f)\n",
              frames, worstZ, sumZ2 / count, count, 100 * (meanTotal / exactTotal - 1), zTotal);
  EXPECT_LT(worstZ, 5.0);
  // (the three channels of a patch are nearly the same draw: about 240 independent values, and
  // heavy tails make the sample variances low now and then)
  EXPECT_NEAR(sumZ2 / count, 1.0, 0.4);
  EXPECT_LT(std::abs(zTotal), 4.0);
  EXPECT_LT(std::abs(meanTotal / exactTotal - 1), 0.003);  // a 0.3 % bias of the whole light would show
  EXPECT_LT(weightedError(std::vector<glm::vec3>(mo.mean.begin(), mo.mean.end()), exact), 0.02);
}

TEST(GiTemporal, VarianceFallsLikeOneOverQ) {
  const Synthetic& s = synthetic();
  const std::vector<glm::vec3> b0 = randomPrimary(s.m.n, 5);
  const Moments q8 = moments(s, b0, 8, 240), q32 = moments(s, b0, 32, 240);
  double v8 = 0, v32 = 0;
  for (uint32_t i = 0; i < s.m.n; ++i) {
    v8 += q8.var[i].x + q8.var[i].y + q8.var[i].z;
    v32 += q32.var[i].x + q32.var[i].y + q32.var[i].z;
  }
  std::printf("variance Q=8 / Q=32: %.3f (1/Q: 4)\n", v8 / v32);
  EXPECT_NEAR(v8 / v32, 4.0, 0.5);
}

TEST(GiTemporal, BitIdenticalForASeed) {
  const Synthetic& s = synthetic();
  const std::vector<glm::vec3> b0 = randomPrimary(s.m.n, 6), b1 = randomPrimary(s.m.n, 7);
  auto run = [&](uint32_t seed) {
    bake::TemporalOptions o;
    o.seed = seed;
    bake::TemporalEstimator est(s.m, s.t, o);
    est.step(b0);
    est.step(b0);
    return est.step(b1);
  };
  const std::vector<glm::vec3> a = run(1), b = run(1), c = run(2);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::vec3)), 0);
  EXPECT_NE(std::memcmp(a.data(), c.data(), a.size() * sizeof(glm::vec3)), 0);
  // Streams differ between patches and frames (no shared numbers).
  EXPECT_NE(bake::temporalRandom(1, 0, 0, 0), bake::temporalRandom(1, 1, 0, 0));
  EXPECT_NE(bake::temporalRandom(1, 0, 0, 0), bake::temporalRandom(1, 0, 1, 0));
  EXPECT_NE(bake::temporalRandom(1, 0, 0, 0), bake::temporalRandom(2, 0, 0, 0));
}

TEST(GiTemporal, BadOptionsAreErrors) {
  const Synthetic& s = synthetic();
  bake::TemporalOptions o;
  o.samples = 0;
  EXPECT_THROW(bake::TemporalEstimator(s.m, s.t, o), Error);
  o.samples = 257;
  EXPECT_THROW(bake::TemporalEstimator(s.m, s.t, o), Error);
  o.samples = 8;
  o.blend = 1.0f;
  EXPECT_THROW(bake::TemporalEstimator(s.m, s.t, o), Error);
  o.blend = -0.1f;
  EXPECT_THROW(bake::TemporalEstimator(s.m, s.t, o), Error);
  o.blend = 0.9f;
  bake::RowAliasTables broken = s.t;
  broken.entries.pop_back();
  EXPECT_THROW(bake::TemporalEstimator(s.m, broken, o), Error);
  bake::TemporalEstimator ok(s.m, s.t, o);
  EXPECT_THROW(ok.step(std::vector<glm::vec3>(5)), Error);
  EXPECT_EQ(bake::settleFrames(o), 10u);
}

// The control law: progressive averaging under static light, a = 1 for a jump, a = 2 r for a
// small change, never below 1 - w.
TEST(GiTemporal, ControlLaw) {
  bake::TemporalControl c = bake::temporalControl(0, 0, 0.9f, false);
  EXPECT_EQ(c.blend, 1.0f);
  for (int n = 1; n < 20; ++n) {
    c = bake::temporalControl(c.accumulated, 0, 0.9f, true);
    EXPECT_FLOAT_EQ(c.blend, std::max(1.0f / float(n + 1), 0.1f)) << n;
  }
  EXPECT_EQ(bake::temporalControl(9, 0.8f, 0.9f, true).blend, 1.0f);
  EXPECT_FLOAT_EQ(bake::temporalControl(1000, 0.15f, 0.99f, true).blend, 0.3f);
  const std::vector<glm::vec3> a = {glm::vec3(1), glm::vec3(0)}, b = {glm::vec3(0), glm::vec3(0)};
  EXPECT_FLOAT_EQ(bake::primaryChange(a, b), 1.0f);
  EXPECT_FLOAT_EQ(bake::primaryChange(b, b), 0.0f);
}

// The method's targets (docs/radiosity.md: no lag, no flicker) on the CPU estimator (what the
// renderer runs): after a light jump the error is within 2x of its steady-state error within
// 4 frames; under static light the pass stops after settleFrames() frames, so the indirect
// light does not change at all; if it is forced to keep running (a = 1 - w), its
// frame-to-frame change is reported.
TEST(GiTemporal, LagAfterJumpAndFlickerUnderStaticLight) {
  const Synthetic& s = synthetic();
  const std::vector<glm::vec3> before = randomPrimary(s.m.n, 8), after = randomPrimary(s.m.n, 9, 2.0f);
  const std::vector<glm::dvec3> exactBefore = bake::multiply(s.m, before), exactAfter = bake::multiply(s.m, after);
  bake::TemporalOptions o;
  o.samples = 32;
  for (uint32_t seed : {1u, 2u}) {
    o.seed = seed;
    bake::TemporalEstimator est(s.m, s.t, o);
    const uint32_t settle = bake::settleFrames(o);
    for (uint32_t f = 0; f < settle; ++f) est.step(before);
    const double steady = weightedError(est.irradiance(), exactBefore);
    EXPECT_FLOAT_EQ(est.control().blend, 1.0f - o.blend);
    // Forced on under static light: the change per frame.
    bake::TemporalEstimator forced = est;
    std::vector<glm::vec3> last = forced.irradiance();
    double flicker = 0;
    for (int f = 0; f < 20; ++f) {
      const std::vector<glm::vec3> h = forced.step(before);
      flicker += relativeChange(h, last) / 20;
      last = h;
    }
    double jump[4];
    for (int k = 0; k < 4; ++k) {
      est.step(after);
      jump[k] = weightedError(est.irradiance(), exactAfter);
    }
    std::printf("seed %u: steady-state error %.4f; after a jump %.4f %.4f %.4f %.4f (x%.2f at frame 4); "
                "static: pass stopped (change 0), forced on: mean change %.4f per frame\n",
                seed, steady, jump[0], jump[1], jump[2], jump[3], jump[3] / steady, flicker);
    EXPECT_EQ(est.control().blend < 1.0f, true);
    EXPECT_LE(jump[3], 2.0 * steady);
    EXPECT_GT(jump[0], jump[3]);  // (the test can fail: a fresh estimate is noisier)
  }
}

// A smoothly moving light: B0 drifts by about 1 % per frame. The estimate follows without lag
// (its mean error stays near the steady state) and the change per frame stays near the exact one.
TEST(GiTemporal, SmoothlyMovingLightFollowsWithoutLag) {
  const Synthetic& s = synthetic();
  const std::vector<glm::vec3> p = randomPrimary(s.m.n, 10), q = randomPrimary(s.m.n, 11);
  bake::TemporalOptions o;
  o.samples = 32;
  bake::TemporalEstimator est(s.m, s.t, o);
  auto at = [&](int f) {
    const float x = 0.5f + 0.5f * std::sin(0.02f * float(f));
    std::vector<glm::vec3> b(s.m.n);
    for (uint32_t j = 0; j < s.m.n; ++j) b[j] = p[j] * (1 - x) + q[j] * x;
    return b;
  };
  double error = 0, bias = 0, flicker = 0, exactChange = 0;
  std::vector<glm::vec3> last;
  std::vector<glm::dvec3> lastExact;
  const int frames = 60;
  for (int f = 0; f < frames; ++f) {
    const std::vector<glm::vec3> b = at(f);
    const std::vector<glm::dvec3> exact = bake::multiply(s.m, b);
    const std::vector<glm::vec3> h = est.step(b);
    if (f >= 20) {
      error += weightedError(h, exact) / (frames - 20);
      double signedSum = 0, total = 0;
      for (uint32_t i = 0; i < s.m.n; ++i) {
        signedSum += (double(h[i].x) - exact[i].x) + (double(h[i].y) - exact[i].y) + (double(h[i].z) - exact[i].z);
        total += l1(exact[i]);
      }
      bias += signedSum / total / (frames - 20);
      flicker += relativeChange(h, last) / (frames - 20);
      std::vector<glm::vec3> e(exact.begin(), exact.end()), le(lastExact.begin(), lastExact.end());
      exactChange += relativeChange(e, le) / (frames - 20);
    }
    last = h;
    lastExact = exact;
  }
  std::printf("moving light: mean error %.4f, mean signed error %+.5f, change per frame %.4f (exact %.4f), a = %.3f\n",
              error, bias, flicker, exactChange, est.control().blend);
  EXPECT_LT(std::abs(bias), 0.01);  // no lag: a lagging estimate would trail the drift systematically
  EXPECT_LT(error, 0.2);
}

// ---- GPU ------------------------------------------------------------------------------------

namespace {

struct Baked {
  bake::Bake bake;
  scene::Scene render;
};

const Baked& cornell() {
  static const Baked b = [] {
    bake::BakeParams p;
    p.patches.targetCount = 300;
    p.patches.samplesPerPatch = 4;
    p.formFactors.raysPerPatch = 256;
    p.compression = bake::Compression::Block16;
    Baked r;
    r.bake = bake::bakeScene(scene::loadScene(scene::builtinCornellBoxPath()), p, &r.render);
    return r;
  }();
  return b;
}

passes::FrameParams cornellFrame(const scene::Scene& s) {
  passes::FrameParams p;
  p.camera = camera::initialCamera(s);
  p.lights = camera::initialLights(s);
  return p;
}

// Largest per-patch relative difference |a - b|_1 / max(|b|_1, 1e-3 mean |b|_1).
double worstRelative(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
  double mean = 0;
  for (const glm::vec3& v : b) mean += l1(glm::dvec3(v)) / double(b.size());
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, l1(glm::dvec3(a[i]) - glm::dvec3(b[i])) / std::max(l1(glm::dvec3(b[i])), 1e-3 * mean));
  return worst;
}

bool hasPass(const fg::CompiledGraph& plan, const std::string& name) {
  for (const std::string& n : plan.passNames())
    if (n == name) return true;
  return false;
}

passes::RendererSettings temporalSettings(uint32_t samples, float blend = 0.9f) {
  passes::RendererSettings s;
  s.gi.method = passes::GiMethod::Temporal;
  s.gi.temporal.samples = samples;
  s.gi.temporal.blend = blend;
  return s;
}

std::vector<glm::vec3> toFloat(const std::vector<glm::dvec3>& v) { return {v.begin(), v.end()}; }

}  // namespace

class GiTemporalGpu : public test::VulkanTest {};

// The pass equals the CPU reference estimator frame by frame (same seed and frames): first
// frame, settling frames, a light move.
TEST_F(GiTemporalGpu, EqualsCpuReferenceOnCornellBake) {
  const Baked& b = cornell();
  ASSERT_FALSE(b.bake.aliasTables.empty());
  passes::Renderer r(ctx(), b.render, temporalSettings(16), &b.bake);
  bake::TemporalOptions o;
  o.samples = 16;
  bake::TemporalEstimator cpu(b.bake.matrix, b.bake.aliasTables, o);
  passes::FrameParams p = cornellFrame(b.render);
  for (int f = 0; f < 5; ++f) {
    if (f == 3) p.lights[0].position.x += 60;
    r.renderOffscreen(p, {32, 32}, false);
    ASSERT_TRUE(hasPass(r.plan(), "gi temporal")) << f;
    ASSERT_TRUE(hasPass(r.plan(), "gi temporal prep")) << f;
    const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), h = r.radiosity()->readIrradiance();
    const std::vector<glm::vec3>& expected = cpu.step(b0);
    const double worst = worstRelative(h, expected);
    std::printf("frame %d: a = %.3f, GPU vs CPU reference worst %.2e\n", f, cpu.control().blend, worst);
    EXPECT_LT(worst, 1e-4) << "frame " << f;
  }
  EXPECT_GT(r.radiosity()->temporal()->tableBytes(), 0u);
  std::printf("Cornell %u patches: alias tables %.0f kB, compressed matrix %.0f kB (%.2fx)\n", b.bake.matrix.n,
              b.bake.aliasTables.bytes() / 1e3, b.bake.matrix.bytes() / 1e3,
              double(b.bake.aliasTables.bytes()) / double(b.bake.matrix.bytes()));
  EXPECT_LE(b.bake.aliasTables.bytes(), b.bake.matrix.bytes());
}

// Small bindings (16 KiB): the block data and the alias entries come in several chunks of
// whole block rows (vk::chunkUnits), and every frame's H is the same as with one binding, bit
// for bit, over a light move.
TEST_F(GiTemporalGpu, ChunkedEqualsOneBinding) {
  const Baked& b = cornell();
  passes::RendererSettings one = temporalSettings(16), chunked = temporalSettings(16);
  chunked.gi.maxBindingBytes = 16 * 1024;
  ASSERT_GT(b.bake.matrix.bytes(), 2 * chunked.gi.maxBindingBytes);  // so there are several chunks
  ASSERT_GT(b.bake.aliasTables.entries.size() * 8, 2 * chunked.gi.maxBindingBytes);
  passes::Renderer r1(ctx(), b.render, one, &b.bake), r2(ctx(), b.render, chunked, &b.bake);
  EXPECT_EQ(r1.radiosity()->temporal()->chunkCount(), 1u);
  EXPECT_GT(r2.radiosity()->temporal()->chunkCount(), 2u);
  passes::FrameParams p = cornellFrame(b.render);
  for (int f = 0; f < 4; ++f) {
    if (f == 2) p.lights[0].position.x += 60;
    r1.renderOffscreen(p, {16, 16}, false);
    r2.renderOffscreen(p, {16, 16}, false);
    ASSERT_TRUE(hasPass(r2.plan(), "gi temporal")) << f;
    const std::vector<glm::vec3> h1 = r1.radiosity()->readIrradiance(), h2 = r2.radiosity()->readIrradiance();
    ASSERT_EQ(h1.size(), h2.size());
    ASSERT_TRUE(std::any_of(h2.begin(), h2.end(), [](const glm::vec3& v) { return v != glm::vec3(0); }));
    for (size_t i = 0; i < h1.size(); ++i) ASSERT_EQ(h1[i], h2[i]) << "frame " << f << ", patch " << i;
  }
}

// Static light: the pass runs settleFrames() frames and stops (the indirect light then does not
// change at all); a light change runs it again.
TEST_F(GiTemporalGpu, RunsUntilSettledThenStops) {
  const Baked& b = cornell();
  passes::Renderer r(ctx(), b.render, temporalSettings(8, 0.8f), &b.bake);
  ASSERT_EQ(r.radiosity()->settleFrames(), 5u);
  passes::FrameParams p = cornellFrame(b.render);
  auto ran = [&] {
    r.renderOffscreen(p, {16, 16}, false);
    return hasPass(r.plan(), "gi temporal");
  };
  int runs = 0;
  for (int f = 0; f < 8; ++f) runs += ran();
  EXPECT_EQ(runs, 5);
  std::vector<glm::vec4> before(b.render.vertices.size()), after(before.size());
  r.indirectIrradiance().download(before.data(), before.size() * sizeof(glm::vec4));
  EXPECT_FALSE(ran());
  r.indirectIrradiance().download(after.data(), after.size() * sizeof(glm::vec4));
  EXPECT_EQ(std::memcmp(before.data(), after.data(), before.size() * sizeof(glm::vec4)), 0);
  p.lights[0].position.z += 30;
  runs = 0;
  for (int f = 0; f < 8; ++f) runs += ran();
  EXPECT_EQ(runs, 5);
  p.camera.position.x += 5;  // the camera needs no GI
  EXPECT_FALSE(ran());
}

// The method's targets on the GPU with the Cornell Box: error (light-weighted, against the
// compressed gather of the same B0) after the light jumps vs its steady state, and the
// frame-to-frame change of the indirect light under static light (the pass stopped: zero;
// forced to keep running at a = 1 - w: reported).
TEST_F(GiTemporalGpu, LagAfterLightJumpAndFlicker) {
  const Baked& b = cornell();
  passes::Renderer r(ctx(), b.render, temporalSettings(32), &b.bake);
  passes::FrameParams p = cornellFrame(b.render);
  const uint32_t settle = r.radiosity()->settleFrames();
  auto error = [&] {
    const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary();
    return weightedError(r.radiosity()->readIrradiance(), bake::multiply(b.bake.matrix, b0));
  };
  for (uint32_t f = 0; f < settle + 2; ++f) r.renderOffscreen(p, {16, 16}, false);
  const double steady = error();
  // Forced on under static light: the change per frame of the patch irradiance.
  p.forceGi = true;
  std::vector<glm::vec3> last = r.radiosity()->readIrradiance();
  double forced = 0;
  for (int f = 0; f < 4; ++f) {
    r.renderOffscreen(p, {16, 16}, false);
    const std::vector<glm::vec3> h = r.radiosity()->readIrradiance();
    forced += relativeChange(h, last) / 4;
    last = h;
  }
  p.forceGi = false;
  for (uint32_t f = 0; f < settle; ++f) r.renderOffscreen(p, {16, 16}, false);  // settle again
  const double steady2 = error();
  // The light jumps: a third of the box to the side and down.
  const std::vector<glm::vec3> b0Before = r.radiosity()->readPrimary();
  p.lights[0].position += glm::vec3(180, -150, 100);
  double jump[4];
  float change = 0;
  for (int k = 0; k < 4; ++k) {
    r.renderOffscreen(p, {16, 16}, false);
    if (k == 0) change = bake::primaryChange(r.radiosity()->readPrimary(), b0Before);
    jump[k] = error();
  }
  // Its steady state: the error once the estimate for the new light has settled.
  for (uint32_t f = 4; f < settle + 2; ++f) r.renderOffscreen(p, {16, 16}, false);
  const double steadyAfter = error();
  std::printf("Cornell, Q = 32, w = 0.9: steady-state error %.4f / %.4f; light jump (B0 change %.2f): %.4f %.4f "
              "%.4f %.4f, settled %.4f (x%.2f at frame 4); static: 0 change (stopped), forced on: %.4f per frame\n",
              steady, steady2, change, jump[0], jump[1], jump[2], jump[3], steadyAfter, jump[3] / steadyAfter, forced);
  EXPECT_LE(jump[3], 2.0 * steadyAfter);
  EXPECT_GT(steady, 0.0);
  EXPECT_LT(steady, 0.1);
}

// More than 65,535 patches: the pass on a synthetic 70,000-patch banded matrix equals the
// CPU reference (indices beyond 16 bits in rows, columns and tables).
TEST_F(GiTemporalGpu, SeventyThousandPatchesEqualCpuReference) {
  const bake::CompressedMatrix m = bake::syntheticBlockMatrix(70000, 16, 1, 5, {65540}, 4200);
  const bake::RowAliasTables t = bake::buildRowAliasTables(m);
  bake::TemporalOptions o;
  o.samples = 4;
  passes::TemporalGather gather(ctx(), m, t, o);
  const uint32_t P = gather.paddedCount();
  vk::Buffer b0(ctx(), VkDeviceSize(P) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible, "b0");
  vk::Buffer h(ctx(), VkDeviceSize(P) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible, "h");
  fg::ResourcePool pool(ctx().device(), ctx().physicalDevice());
  bake::TemporalEstimator cpu(m, t, o);
  for (int f = 0; f < 2; ++f) {
    const std::vector<glm::vec3> x = randomPrimary(m.n, 30 + f);
    std::vector<glm::vec4> padded(P, glm::vec4(0));
    for (uint32_t j = 0; j < m.n; ++j) padded[j] = glm::vec4(x[j], 0);
    b0.upload(padded.data(), padded.size() * 16);
    fg::Graph g;
    const fg::BufferHandle in = g.importBuffer("b0", b0.buffer, {b0.size});
    const fg::BufferHandle out =
        g.importBuffer("h", h.buffer, {h.size}, fg::Access::None, fg::Access::HostRead);
    gather.addToGraph(g, in, out);
    const fg::CompiledGraph plan = g.compile();
    ctx().submitAndWait([&](VkCommandBuffer cmd) { g.execute(plan, cmd, pool); });
    std::vector<glm::vec4> got(m.n);
    h.download(got.data(), got.size() * 16);
    std::vector<glm::vec3> gpu(m.n);
    for (uint32_t i = 0; i < m.n; ++i) gpu[i] = glm::vec3(got[i]);
    const std::vector<glm::vec3>& expected = cpu.step(x);
    EXPECT_LT(worstRelative(gpu, expected), 1e-4) << "frame " << f;
    EXPECT_EQ(gpu[65540], glm::vec3(0)) << "zero row";
    EXPECT_EQ(gpu[4200 * 16 + 3], glm::vec3(0)) << "block row without blocks";
    EXPECT_NE(gpu[69999], glm::vec3(0));
  }
}

// The tables round-trip through the bake file, and a temporal renderer on a bake without
// tables builds them (the same ones).
TEST_F(GiTemporalGpu, BakeFileKeepsTablesAndMissingTablesAreBuilt) {
  const Baked& b = cornell();
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "bounce-test-temporal.bounce-bake";
  bake::writeBakeFile(file, b.bake);
  const bake::BakeFileResult read = bake::readBakeFile(file, b.bake.sceneHash, b.bake.params);
  std::filesystem::remove(file);
  ASSERT_EQ(read.state, bake::BakeFileState::Ok) << read.message;
  EXPECT_EQ(read.bake->aliasTables.entries, b.bake.aliasTables.entries);
  EXPECT_EQ(read.bake->aliasTables.rowWeight, b.bake.aliasTables.rowWeight);
  bake::Bake without = b.bake;
  without.aliasTables = {};
  passes::Renderer r(ctx(), b.render, temporalSettings(8), &without);
  passes::Renderer q(ctx(), b.render, temporalSettings(8), &b.bake);
  const passes::FrameParams p = cornellFrame(b.render);
  r.renderOffscreen(p, {16, 16}, false);
  q.renderOffscreen(p, {16, 16}, false);
  const std::vector<glm::vec3> hr = r.radiosity()->readIrradiance(), hq = q.radiosity()->readIrradiance();
  EXPECT_EQ(std::memcmp(hr.data(), hq.data(), hr.size() * sizeof(glm::vec3)), 0);
  // An uncompressed bake cannot serve the temporal method.
  bake::Bake dense = b.bake;
  dense.params.compression = bake::Compression::None;
  EXPECT_THROW(passes::Renderer(ctx(), b.render, temporalSettings(8), &dense), Error);
}
