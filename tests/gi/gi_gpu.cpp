// The GI passes on lavapipe against their CPU references, on bakes of the built-in Cornell
// Box: the gather (compressed: the double-precision decode of the same blocks; dense and
// iterative: the double-precision solve from the form factors), light injection (Lambert's
// polygon formula times ray-cast visibility), the spread to vertices, when the passes run,
// colour bleeding in the image, scale invariance and hard cases (no NaN/Inf).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "engine/camera/scene_view.h"
#include "engine/bake/bake_scene.h"
#include "engine/bake/reference.h"
#include "engine/error.h"
#include "engine/pathtrace/path_tracer.h"
#include "passes/renderer.h"
#include "tests/support/direct_reference.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

struct Baked {
  bake::Bake bake;
  scene::Scene render;
};

bake::BakeParams smallParams(bake::Compression c, int bounces = bake::kInfiniteBounces) {
  bake::BakeParams p;
  p.patches.targetCount = 400;
  p.patches.samplesPerPatch = 8;
  p.formFactors.raysPerPatch = 1024;
  p.bounces = bounces;
  p.compression = c;
  return p;
}

// One bake per parameter set for the whole file (bakes are deterministic).
const Baked& cornellBake(bake::Compression c, int bounces = bake::kInfiniteBounces) {
  static std::map<std::pair<int, int>, Baked> cache;
  auto key = std::make_pair(int(c), bounces);
  auto it = cache.find(key);
  if (it == cache.end()) {
    const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
    Baked b;
    b.bake = bake::bakeScene(source, smallParams(c, bounces), &b.render);
    it = cache.emplace(key, std::move(b)).first;
  }
  return it->second;
}

std::vector<glm::vec3> albedos(const bake::Bake& b) {
  std::vector<glm::vec3> a;
  for (const bake::Patch& p : b.patches.patches) a.push_back(p.albedo);
  return a;
}

double l1(glm::dvec3 v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); }

// Largest per-patch relative difference |a - b|_1 / max(|b|_1, 1e-3 mean |b|_1).
double worstRelative(const std::vector<glm::vec3>& a, const std::vector<glm::dvec3>& b) {
  double mean = 0;
  for (const glm::dvec3& v : b) mean += l1(v) / double(b.size());
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, l1(glm::dvec3(a[i]) - b[i]) / std::max(l1(b[i]), 1e-3 * mean));
  return worst;
}

// Mean per-patch relative difference, with the same floor.
double meanRelative(const std::vector<glm::vec3>& a, const std::vector<glm::dvec3>& b) {
  double mean = 0, sum = 0;
  for (const glm::dvec3& v : b) mean += l1(v) / double(b.size());
  for (size_t i = 0; i < a.size(); ++i) sum += l1(glm::dvec3(a[i]) - b[i]) / std::max(l1(b[i]), 1e-3 * mean);
  return a.empty() ? 0.0 : sum / double(a.size());
}

passes::FrameParams cornellFrame(const scene::Scene& s) {
  passes::FrameParams p;
  p.camera = camera::initialCamera(s);
  p.lights = camera::initialLights(s);
  return p;
}

bool allFinite(const std::vector<glm::vec3>& v) {
  for (const glm::vec3& x : v)
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) return false;
  return true;
}

bool hasPass(const fg::CompiledGraph& plan, const std::string& name) {
  for (const std::string& n : plan.passNames())
    if (n == name) return true;
  return false;
}

class GiGpu : public test::VulkanTest {};

TEST_F(GiGpu, CompressedGatherEqualsCpuDecodeOfTheSameBlocks) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  r.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
  const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), h = r.radiosity()->readIrradiance();
  ASSERT_TRUE(allFinite(h));
  const std::vector<glm::dvec3> expected = bake::multiply(b.bake.matrix, b0);
  EXPECT_LT(worstRelative(h, expected), 1e-4);
}

TEST_F(GiGpu, GatherInChunksEqualsOneBinding) {
  // Small bindings: the compressed matrix (texel-buffer views of whole block rows, 16 KiB) and
  // the dense one (storage ranges of 64-row multiples, 256 KiB) come in several chunks; the
  // result is the same as with one binding, bit for bit.
  for (bake::Compression c : {bake::Compression::Block16, bake::Compression::Block8, bake::Compression::None}) {
    const Baked& b = cornellBake(c);
    const bool dense = c == bake::Compression::None;
    passes::RendererSettings one, chunked;
    chunked.gi.maxBindingBytes = dense ? 256 * 1024 : 16 * 1024;
    const uint64_t bytes = dense ? b.bake.dense.bytes() / 3 : b.bake.matrix.bytes();
    EXPECT_GT(bytes, 2 * chunked.gi.maxBindingBytes) << bake::compressionName(c);  // so there are several chunks
    passes::Renderer r1(ctx(), b.render, one, &b.bake), r2(ctx(), b.render, chunked, &b.bake);
    r1.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
    r2.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
    const std::vector<glm::vec3> h1 = r1.radiosity()->readIrradiance(), h2 = r2.radiosity()->readIrradiance();
    ASSERT_EQ(h1.size(), h2.size());
    ASSERT_TRUE(allFinite(h2));
    for (size_t i = 0; i < h1.size(); ++i) ASSERT_EQ(h1[i], h2[i]) << bake::compressionName(c) << " patch " << i;
  }
}

TEST_F(GiGpu, DenseGatherEqualsDoubleReference) {
  for (int bounces : {bake::kInfiniteBounces, 1, 3}) {
    const Baked& b = cornellBake(bake::Compression::None, bounces);
    passes::Renderer r(ctx(), b.render, {}, &b.bake);
    r.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
    const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), h = r.radiosity()->readIrradiance();
    const std::vector<glm::dvec3> expected =
        bake::referenceIndirect(b.bake.formFactors, albedos(b.bake), b0, bounces);
    EXPECT_LT(worstRelative(h, expected), 1e-4) << "bounces " << bake::bouncesName(bounces);
  }
}

TEST_F(GiGpu, IterativeBouncesEqualDoubleReference) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  for (int k : {1, 3, 8}) {
    passes::RendererSettings settings;
    settings.gi.method = passes::GiMethod::Iterative;
    settings.gi.iterativeBounces = k;
    passes::Renderer r(ctx(), b.render, settings, &b.bake);
    r.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
    EXPECT_TRUE(hasPass(r.plan(), "gi bounce " + std::to_string(k)));
    const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), h = r.radiosity()->readIrradiance();
    const std::vector<glm::dvec3> expected = bake::referenceIndirect(b.bake.formFactors, albedos(b.bake), b0, k);
    EXPECT_LT(worstRelative(h, expected), 1e-4) << k << " bounces";
  }
}

// The classic gather over F's non-zeros (CSR): the double reference within 1e-4, the dense
// classic gather within float rounding, and the same bit for bit in chunks of small views
// (16 KiB: several chunks of whole rows) as in one.
TEST_F(GiGpu, SparseIterativeBouncesEqualDoubleReference) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  EXPECT_GT(b.bake.formFactors.nonZeros() * 8, 2 * 16 * 1024u);  // so the chunked run has several chunks
  for (int k : {1, 3, 8}) {
    passes::RendererSettings dense, sparse, chunked;
    dense.gi.method = sparse.gi.method = chunked.gi.method = passes::GiMethod::Iterative;
    dense.gi.iterativeBounces = sparse.gi.iterativeBounces = chunked.gi.iterativeBounces = k;
    sparse.gi.iterativeSparse = chunked.gi.iterativeSparse = true;
    chunked.gi.maxBindingBytes = 16 * 1024;
    passes::Renderer rd(ctx(), b.render, dense, &b.bake), rs(ctx(), b.render, sparse, &b.bake),
        rc(ctx(), b.render, chunked, &b.bake);
    for (passes::Renderer* r : {&rd, &rs, &rc}) r->renderOffscreen(cornellFrame(b.render), {64, 64}, false);
    EXPECT_TRUE(hasPass(rs.plan(), "gi bounce " + std::to_string(k)));
    const std::vector<glm::vec3> b0 = rs.radiosity()->readPrimary(), h = rs.radiosity()->readIrradiance();
    ASSERT_TRUE(allFinite(h));
    const std::vector<glm::dvec3> expected = bake::referenceIndirect(b.bake.formFactors, albedos(b.bake), b0, k);
    EXPECT_LT(worstRelative(h, expected), 1e-4) << k << " bounces";
    const std::vector<glm::vec3> hd = rd.radiosity()->readIrradiance();
    std::vector<glm::dvec3> hdd(hd.begin(), hd.end());
    EXPECT_LT(worstRelative(h, hdd), 1e-5) << k << " bounces, against the dense F";
    const std::vector<glm::vec3> hc = rc.radiosity()->readIrradiance();
    ASSERT_EQ(h.size(), hc.size());
    for (size_t i = 0; i < h.size(); ++i) ASSERT_EQ(h[i], hc[i]) << k << " bounces, patch " << i;
    // The sparse F holds 8 bytes per non-zero, far less than the dense rows.
    EXPECT_LT(rs.radiosity()->bytes(), rd.radiosity()->bytes());
  }
}

// --gi auto: the classic gather over F's non-zeros where K x 8 bytes a non-zero is less than
// the matrix, else (and always for infinite bounces) the multi-bounce gather.
TEST(GiChoice, FewerBytesPerFrameDecide) {
  bake::Bake b;
  b.params.compression = bake::Compression::Block16;
  b.matrix.blockData.assign(1000, 0);  // 4000 bytes
  b.formFactors.value.assign(100, 0.5f);
  b.formFactors.column.assign(100, 0);
  b.params.bounces = 3;  // 2400 bytes of F per frame
  passes::GiChoice c = passes::chooseGi(b);
  EXPECT_EQ(c.method, passes::GiMethod::Iterative);
  EXPECT_TRUE(c.iterativeSparse);
  EXPECT_EQ(c.iterativeBounces, 3);
  EXPECT_EQ(c.sparseBytes, 2400u);
  EXPECT_EQ(c.gatherBytes, b.matrix.bytes());
  b.params.bounces = 5;  // 4000 bytes: not fewer
  c = passes::chooseGi(b);
  EXPECT_EQ(c.method, passes::GiMethod::MultiBounce);
  EXPECT_FALSE(c.iterativeSparse);
  b.params.bounces = bake::kInfiniteBounces;
  c = passes::chooseGi(b);
  EXPECT_EQ(c.method, passes::GiMethod::MultiBounce);
  EXPECT_EQ(c.sparseBytes, 0u);
  // A first bounce outside the matrix reads F's entries, or the sender samples' in their place.
  b.matrix.firstBounceSeparate = true;
  EXPECT_EQ(passes::chooseGi(b).gatherBytes, b.matrix.bytes() + 800u);
  b.senderFormFactors.value.assign(250, 0.2f);
  b.senderFormFactors.column.assign(250, 0);
  b.senderFormFactors.rowStart.assign(11, 0);
  EXPECT_EQ(passes::chooseGi(b).gatherBytes, b.matrix.bytes() + 2000u + 44u);
  // A dense matrix weighs its fp32 RGB entries.
  b.params.compression = bake::Compression::None;
  b.params.bounces = 8;
  b.dense.n = 10;  // 1200 bytes, less than 6400
  c = passes::chooseGi(b);
  EXPECT_EQ(c.method, passes::GiMethod::MultiBounce);
  EXPECT_EQ(c.gatherBytes, 1200u);
}

// A matrix without its first bounce (its blocks encode T - F, gi first bounce adds F B0):
// the GPU equals the CPU decode plus F B0 within 1e-4, the blocks alone miss the light that
// comes straight from the senders, and the whole stays within the stated bound of the exact
// solution. With the temporal method the first bounce is added to its estimate the same way.
// The temporal method over a bake whose matrix leaves the first bounce out: three frames, each
// H = the CPU estimator's blocks part + firstBounce(the frame's GI passes) within 1e-4.
template <class FirstBounce>
void expectTemporalPlusFirstBounce(vk::Context& ctx, const Baked& b, const FirstBounce& firstBounce) {
  passes::RendererSettings temporal;
  temporal.gi.method = passes::GiMethod::Temporal;
  temporal.gi.temporal.samples = 16;
  passes::Renderer rt(ctx, b.render, temporal, &b.bake);
  bake::TemporalEstimator cpu(b.bake.matrix, b.bake.aliasTables, temporal.gi.temporal);
  for (int f = 0; f < 3; ++f) {
    rt.renderOffscreen(cornellFrame(b.render), {32, 32}, false);
    EXPECT_TRUE(hasPass(rt.plan(), "gi first bounce")) << f;
    const std::vector<glm::vec3>& estimate = cpu.step(rt.radiosity()->readPrimary());
    std::vector<glm::dvec3> expected = firstBounce(*rt.radiosity());
    for (size_t i = 0; i < expected.size(); ++i) expected[i] += glm::dvec3(estimate[i]);
    EXPECT_LT(worstRelative(rt.radiosity()->readIrradiance(), expected), 1e-4) << "temporal frame " << f;
  }
}

TEST_F(GiGpu, FirstBounceOutsideTheMatrix) {
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  bake::BakeParams params = smallParams(bake::Compression::Block16);
  params.firstBounce = bake::FirstBounce::Separate;
  params.senderSamples = false;  // the patches' B0 (FirstBounceOverSenderSamples: the samples')
  Baked b;
  b.bake = bake::bakeScene(source, params, &b.render);
  ASSERT_TRUE(b.bake.matrix.firstBounceSeparate);
  EXPECT_FALSE(cornellBake(bake::Compression::Block16).bake.matrix.firstBounceSeparate)
      << "auto keeps it in the matrix where F's entries outweigh a quarter of the blocks";
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  r.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
  EXPECT_TRUE(hasPass(r.plan(), "gi first bounce"));
  {
    const Baked& plain = cornellBake(bake::Compression::Block16);
    passes::Renderer q(ctx(), plain.render, {}, &plain.bake);
    q.renderOffscreen(cornellFrame(plain.render), {32, 32}, false);
    EXPECT_FALSE(hasPass(q.plan(), "gi first bounce"));
  }
  const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), h = r.radiosity()->readIrradiance();
  ASSERT_TRUE(allFinite(h));
  EXPECT_LT(worstRelative(h, bake::multiplyTransport(b.bake.matrix, b.bake.formFactors, b0)), 1e-4);
  double all = 0, blocks = 0;
  const std::vector<glm::dvec3> partial = bake::multiply(b.bake.matrix, b0);
  for (size_t i = 0; i < h.size(); ++i) all += l1(glm::dvec3(h[i])), blocks += l1(partial[i]);
  EXPECT_LT(blocks, 0.7 * all) << "the first bounce carries most of a closed box's indirect light";
  const std::vector<glm::dvec3> exact =
      bake::referenceIndirect(b.bake.formFactors, albedos(b.bake), b0, bake::kInfiniteBounces);
  const double meanErr = meanRelative(h, exact);
  EXPECT_LT(meanErr, 0.05);
  std::printf("first bounce outside the matrix: mean relative error %.4f %% against the exact solution\n",
              100 * meanErr);

  expectTemporalPlusFirstBounce(ctx(), b, [&](const passes::RadiosityPasses& gi) {
    return bake::multiply(b.bake.formFactors, gi.readPrimary());
  });
}

// The first bounce over sender samples: F's rows split over (patch, sample) columns by the same
// rays, each sample's own B0 from gi inject; H = the blocks' part + F_s B0_s (the CPU decode and
// sum) for the gather and the temporal method, and still within the bound of the exact
// (patch-level) solution.
TEST_F(GiGpu, FirstBounceOverSenderSamples) {
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  bake::BakeParams params = smallParams(bake::Compression::Block16);
  params.firstBounce = bake::FirstBounce::Separate;
  ASSERT_TRUE(params.senderSamples);
  Baked b;
  b.bake = bake::bakeScene(source, params, &b.render);
  const bake::SparseMatrix &F = b.bake.formFactors, &Fs = b.bake.senderFormFactors;
  const uint32_t n = uint32_t(b.bake.patches.size()), S = b.bake.patches.samplesPerPatch;
  ASSERT_EQ(Fs.rows, n);
  ASSERT_EQ(Fs.cols, uint64_t(n) * S);
  EXPECT_GT(Fs.nonZeros(), F.nonZeros());
  // The same rays: each row's sample columns of patch j add up to F_ij.
  for (uint32_t i = 0; i < n; ++i) {
    std::vector<double> sum(n, 0.0);
    for (uint64_t k = Fs.rowStart[i]; k < Fs.rowStart[i + 1]; ++k) sum[Fs.column[k] / S] += Fs.value[k];
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) {
      ASSERT_NEAR(sum[F.column[k]], F.value[k], 1e-6 * F.value[k]) << i << ", " << F.column[k];
      sum[F.column[k]] = 0;
    }
    for (double v : sum) ASSERT_EQ(v, 0.0) << "row " << i << " has sample columns of a patch F lacks";
  }
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  r.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
  EXPECT_TRUE(hasPass(r.plan(), "gi first bounce"));
  const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), b0s = r.radiosity()->readPrimarySamples(),
                               h = r.radiosity()->readIrradiance();
  ASSERT_EQ(b0s.size(), size_t(n) * S);
  for (uint32_t i = 0; i < n; ++i) {  // the patch's B0 is its samples' mean
    glm::dvec3 mean(0);
    for (uint32_t k = 0; k < S; ++k) mean += glm::dvec3(b0s[size_t(i) * S + k]) / double(S);
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(mean[c], b0[i][c], 1e-5 * std::abs(b0[i][c]) + 1e-9) << i;
  }
  std::vector<glm::dvec3> expected = bake::multiply(b.bake.matrix, b0);
  const std::vector<glm::dvec3> first = bake::multiply(Fs, b0s);
  for (uint32_t i = 0; i < n; ++i) expected[i] += first[i];
  EXPECT_LT(worstRelative(h, expected), 1e-4);
  const std::vector<glm::dvec3> patchLevel = bake::multiplyTransport(b.bake.matrix, F, b0);
  const double fromPatches = meanRelative(h, patchLevel);
  const std::vector<glm::dvec3> exact = bake::referenceIndirect(F, albedos(b.bake), b0, bake::kInfiniteBounces);
  const double meanErr = meanRelative(h, exact);
  EXPECT_GT(fromPatches, 1e-4) << "the samples' light differs from their patches' mean";
  EXPECT_LT(meanErr, 0.05);
  std::printf("sender samples: %.2fx F's non-zeros; H %.3f %% from the patches' B0, %.3f %% from the exact solution\n",
              double(Fs.nonZeros()) / double(F.nonZeros()), 100 * fromPatches, 100 * meanErr);

  expectTemporalPlusFirstBounce(ctx(), b, [&](const passes::RadiosityPasses& gi) {
    return bake::multiply(Fs, gi.readPrimarySamples());
  });
}

// The stated bound of the compressed matrix (docs/measurements.md) for the Cornell Box, whose saturated
// walls are the format's hardest case: mean relative error of the indirect light per patch
// against the exact infinite-bounce solution below 5 % at this coarse 411-patch bake
// (measured 2.6 %).
TEST_F(GiGpu, CompressedGatherWithinStatedBoundOfExactSolution) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  r.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
  const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), h = r.radiosity()->readIrradiance();
  const std::vector<glm::dvec3> exact =
      bake::referenceIndirect(b.bake.formFactors, albedos(b.bake), b0, bake::kInfiniteBounces);
  const double meanErr = meanRelative(h, exact);
  EXPECT_LT(meanErr, 0.05);
  std::printf("compressed gather vs exact: mean relative error %.4f %%\n", 100 * meanErr);
}

// B0 from the shadow maps vs Lambert's formula times ray-cast visibility of the light's
// stratified shadow points (what the cube shadow maps encode; test::areaVisibility), per patch.
TEST_F(GiGpu, InjectionMatchesCpuDirectLight) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  const passes::FrameParams params = cornellFrame(b.render);
  r.renderOffscreen(params, {64, 64}, false);
  const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary();
  const scene::Light& light = params.lights.at(0);
  const glm::dvec3 radiance = glm::dvec3(light.color) * double(light.intensity);
  const bake::PatchSet& ps = b.bake.patches;
  int compared = 0, close = 0;
  double sumGpu = 0, sumCpu = 0;
  for (size_t i = 0; i < ps.size(); ++i) {
    glm::dvec3 e(0);
    for (uint32_t k = 0; k < ps.samplesPerPatch; ++k) {
      const bake::PatchSample& s = ps.samples[i * ps.samplesPerPatch + k];
      const glm::dvec3 x = s.position, n = s.normal;
      if (glm::dot(glm::dvec3(light.direction), x - glm::dvec3(light.position)) <= 0) continue;  // behind it
      e += radiance * test::quadIrradiance(x, n, light) * test::areaVisibility(source, x, n, light);
    }
    e /= double(ps.samplesPerPatch);
    const glm::dvec3 cpu = glm::dvec3(ps.patches[i].albedo) * e + glm::dvec3(ps.patches[i].emission);
    sumGpu += l1(glm::dvec3(b0[i]));
    sumCpu += l1(cpu);
    if (l1(cpu) < 1e-6) continue;
    ++compared;
    if (l1(glm::dvec3(b0[i]) - cpu) <= 0.03 * l1(cpu)) ++close;
  }
  ASSERT_GT(compared, int(ps.size() / 2));
  EXPECT_NEAR(sumGpu / sumCpu, 1.0, 0.02);
  EXPECT_GE(close, int(0.9 * compared)) << close << " of " << compared << " lit patches within 3 %";
}

TEST_F(GiGpu, SpreadBlendsPatchIrradianceIntoVertices) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  r.renderOffscreen(cornellFrame(b.render), {64, 64}, false);
  const std::vector<glm::vec3> h = r.radiosity()->readIrradiance();
  std::vector<glm::vec4> v(b.render.vertices.size());
  r.indirectIrradiance().download(v.data(), v.size() * sizeof(glm::vec4));
  double worst = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    glm::dvec3 e(0);
    const bake::VertexPatchWeights& w = b.bake.patches.vertexWeights[i];
    for (int k = 0; k < 4; ++k) e += double(w.weight[k]) * glm::dvec3(h[w.patch[k]]);
    worst = std::max(worst, l1(glm::dvec3(glm::vec3(v[i])) - e) / std::max(l1(e), 1e-6));
  }
  EXPECT_LT(worst, 1e-5);
}

// The whole bake against ground truth: each patch's H (the GPU gather of the compressed
// infinite-bounce matrix) against the path tracer's indirect irradiance averaged over the
// patch's injection samples (PathTracer::irradiance, exact shadows, 128 paths per sample). The
// same scene's images score SSIM 0.97; here the patches themselves must agree: in total within
// 5 % (measured 0.972 on this 400-patch bake) and patch by patch within 12 % on average by
// area (measured 5.2 %, partly the path tracer's noise).
TEST_F(GiGpu, PatchIrradianceMatchesThePathTracer) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  const passes::FrameParams frame = cornellFrame(b.render);
  r.renderOffscreen(frame, {32, 32}, false);
  const std::vector<glm::vec3> h = r.radiosity()->readIrradiance();
  const bake::PatchSet& ps = b.bake.patches;
  std::vector<pathtrace::PathTracer::IrradianceQuery> q;
  for (const bake::PatchSample& s : ps.samples) q.push_back({s.position, s.normal});
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  const pathtrace::PathTracer pt(source);
  const auto truth = pt.irradiance(q, frame.lights, 128, pathtrace::PathTraceSettings{});
  auto lum = [](glm::dvec3 c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; };
  double ours = 0, ref = 0, err = 0;
  for (size_t i = 0; i < ps.size(); ++i) {
    glm::dvec3 t(0);
    for (uint32_t k = 0; k < ps.samplesPerPatch; ++k) t += glm::dvec3(truth.indirect[i * ps.samplesPerPatch + k]);
    const double a = ps.patches[i].area, e = lum(t / double(ps.samplesPerPatch));
    ours += a * lum(glm::dvec3(h[i]));
    ref += a * e;
    err += a * std::abs(lum(glm::dvec3(h[i])) - e);
  }
  ASSERT_GT(ref, 0.0);
  EXPECT_NEAR(ours / ref, 1.0, 0.05);
  EXPECT_LT(err / ref, 0.12);
}

// The vertex gather (a bake with per-vertex rows) against its double-precision reference from
// the same frame's B0 and H; bad parameters are refused with a message.
TEST_F(GiGpu, VertexGatherEqualsCpuReference) {
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  bake::BakeParams params = smallParams(bake::Compression::Block16);
  params.vertexGather.rays = 1000;
  scene::Scene render;
  const bake::Bake b = bake::bakeScene(source, params, &render);
  ASSERT_EQ(b.vertexGather.rows, render.vertices.size());
  // Counts above 8 bits occur (the GPU's entries keep 10).
  EXPECT_GT(*std::max_element(b.vertexGather.value.begin(), b.vertexGather.value.end()) * 1000.0f, 255.5f);
  passes::Renderer r(ctx(), render, {}, &b);
  r.renderOffscreen(cornellFrame(render), {64, 64}, false);
  const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), h = r.radiosity()->readIrradiance();
  std::vector<glm::vec4> v(render.vertices.size());
  r.indirectIrradiance().download(v.data(), v.size() * sizeof(glm::vec4));
  std::vector<glm::vec3> gpu(v.begin(), v.end());
  const std::vector<glm::dvec3> expected = bake::referenceVertexGather(b.vertexGather, albedos(b), b0, h);
  ASSERT_TRUE(allFinite(gpu));
  EXPECT_LT(worstRelative(gpu, expected), 1e-4);
  // It differs from the spread's patch blend (what it is for), by a few per cent on average.
  double diff = 0, sum = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    glm::dvec3 e(0);
    const bake::VertexPatchWeights& w = b.patches.vertexWeights[i];
    for (int k = 0; k < 4; ++k) e += double(w.weight[k]) * glm::dvec3(h[w.patch[k]]);
    diff += l1(glm::dvec3(gpu[i]) - e);
    sum += l1(e);
  }
  EXPECT_GT(diff / sum, 0.01);
  EXPECT_LT(diff / sum, 0.5);

  // After the other methods' H too (the vertex gather follows whichever pass wrote H).
  for (passes::GiMethod method : {passes::GiMethod::Iterative, passes::GiMethod::Temporal}) {
    passes::RendererSettings settings;
    settings.gi.method = method;
    passes::Renderer q(ctx(), render, settings, &b);
    q.renderOffscreen(cornellFrame(render), {64, 64}, false);
    const std::vector<glm::vec3> qb0 = q.radiosity()->readPrimary(), qh = q.radiosity()->readIrradiance();
    q.indirectIrradiance().download(v.data(), v.size() * sizeof(glm::vec4));
    EXPECT_LT(worstRelative(std::vector<glm::vec3>(v.begin(), v.end()),
                            bake::referenceVertexGather(b.vertexGather, albedos(b), qb0, qh)),
              1e-4)
        << (method == passes::GiMethod::Iterative ? "iterative" : "temporal");
  }

  bake::BakeParams bad = params;
  for (uint32_t rays : {8u, 1024u}) {
    bad.vertexGather.rays = rays;
    try {
      (void)bake::bakeScene(source, bad, nullptr);
      ADD_FAILURE() << rays << " rays accepted";
    } catch (const bounce::Error& e) {
      EXPECT_NE(std::string(e.what()).find("vertex gather: " + std::to_string(rays) + " rays per vertex"), std::string::npos)
          << e.what();
    }
  }
}

// Injection and gather run on the first frame and when the lights change, never otherwise.
TEST_F(GiGpu, PassesRunOnlyWhenLightsChange) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  passes::FrameParams p = cornellFrame(b.render);
  auto ran = [&] {
    r.renderOffscreen(p, {32, 32}, false);
    const bool inject = hasPass(r.plan(), "gi inject"), gather = hasPass(r.plan(), "gi gather"),
               spread = hasPass(r.plan(), "gi spread");
    EXPECT_EQ(inject, gather);
    EXPECT_EQ(inject, spread);
    return inject;
  };
  EXPECT_TRUE(ran());
  EXPECT_FALSE(ran());
  p.camera.position.x += 10;  // camera motion does not need GI
  EXPECT_FALSE(ran());
  p.lights[0].position.x += 20;
  EXPECT_TRUE(ran());
  EXPECT_FALSE(ran());
  p.indirect = false;
  EXPECT_FALSE(ran());
  p.lights[0].position.x -= 20;
  EXPECT_FALSE(ran());  // indirect off: nothing to compute
  p.indirect = true;
  EXPECT_TRUE(ran());
}

// Colour bleeding: the indirect light is redder near the red wall and greener near the green
// one - on the ceiling (in the image, as the difference indirect on - off) and on the blocks'
// sides facing each wall (per patch). The white surfaces and the light are warm, so red
// dominates everywhere in absolute terms; the test compares chromaticity (g / r).
TEST_F(GiGpu, ImageShowsColourBleedingThatTogglesOff) {
  const Baked& b = cornellBake(bake::Compression::Block16);
  passes::Renderer r(ctx(), b.render, {}, &b.bake);
  passes::FrameParams p = cornellFrame(b.render);
  const uint32_t W = 192, H = 192;
  const image::ImageRGBA32F on = r.renderOffscreen(p, {W, H}, true).hdr;
  const std::vector<glm::vec3> h = r.radiosity()->readIrradiance();
  p.indirect = false;
  const image::ImageRGBA32F off = r.renderOffscreen(p, {W, H}, true).hdr;
  const glm::mat4 viewProj = p.camera.projection(1.0f, camera::nearPlane(b.render), 0.0f) * p.camera.view();
  auto added = [&](glm::vec3 world) {
    const glm::vec4 c = viewProj * glm::vec4(world, 1.0f);
    const int x = int((c.x / c.w * 0.5f + 0.5f) * W), y = int((c.y / c.w * 0.5f + 0.5f) * H);
    glm::dvec3 sum(0);
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const size_t i = (size_t(std::clamp(y + dy, 0, int(H) - 1)) * W + std::clamp(x + dx, 0, int(W) - 1)) * 4;
        for (int k = 0; k < 3; ++k) sum[k] += on.pixels[i + k] - off.pixels[i + k];
      }
    return sum / 25.0;
  };
  // The ceiling near the red wall (x = 556) and near the green wall (x = 0).
  const glm::dvec3 nearRed = added({500, 548.7f, 280}), nearGreen = added({56, 548.7f, 280});
  ASSERT_GT(nearRed.r, 0.0);
  ASSERT_GT(nearGreen.r, 0.0);
  EXPECT_GT(nearGreen.g / nearGreen.r, 1.5 * nearRed.g / nearRed.r) << "ceiling: greener near the green wall";
  // The blocks' sides: facing the red wall (+x normal) vs facing the green wall (-x normal).
  glm::dvec3 toRed(0), toGreen(0);
  for (size_t i = 0; i < h.size(); ++i) {
    const bake::Patch& patch = b.bake.patches.patches[i];
    if (patch.centre.x < 50 || patch.centre.x > 500 || patch.centre.y > 320 || std::abs(patch.normal.x) < 0.9) continue;
    (patch.normal.x > 0 ? toRed : toGreen) += glm::dvec3(h[i]);
  }
  ASSERT_GT(toRed.r, 0.0);
  ASSERT_GT(toGreen.r, 0.0);
  EXPECT_GT(toGreen.g / toGreen.r, 1.5 * toRed.g / toRed.r) << "blocks: sides facing the green wall are greener";
  EXPECT_GT(toRed.r / toRed.g, 1.5 * toGreen.r / toGreen.g) << "blocks: sides facing the red wall are redder";
  // Off means off: without indirect light the image is the direct light alone, every time.
  const image::ImageRGBA32F off2 = r.renderOffscreen(p, {W, H}, true).hdr;
  EXPECT_EQ(off.pixels, off2.pixels);
  double added_total = 0;
  for (size_t i = 0; i < on.pixels.size(); i += 4) added_total += on.pixels[i] - off.pixels[i];
  EXPECT_GT(added_total, 0.0);
}

}  // namespace
