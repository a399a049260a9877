// Form factors by ray casting (engine/bake/form_factors.h) on scenes and patch sets built here by
// hand (independent of buildPatches): a closed cube, analytic face-to-face values, reciprocity,
// determinism, scale invariance, bad options, progress, and the speed on Sponza.
#include "engine/bake/form_factors.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <atomic>
#include <cmath>
#include <iostream>
#include <mutex>
#include <string>
#include <vector>

#include "engine/error.h"
#include "tests/gi/form_factor_test.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;
using namespace bounce::bake;

TEST(FormFactors, ClosedCubeRowSumsAreOne) {
  Builder b = insideCube(4);
  FormFactorStats st;
  SparseMatrix F = computeFormFactors(b.scene, b.patches, withRays(256), {}, &st);
  expectWellFormed(F, 96);
  for (uint32_t i = 0; i < F.rows; ++i) EXPECT_NEAR(F.rowSum(i), 1.0, 1e-6) << "row " << i;
  EXPECT_NEAR(st.rowSumMin, 1.0, 1e-6);
  EXPECT_NEAR(st.rowSumMax, 1.0, 1e-6);
  EXPECT_NEAR(st.rowSumMean, 1.0, 1e-6);
  EXPECT_EQ(st.rays, 96u * 256u);
  EXPECT_GT(st.seconds, 0.0);
  // A flat patch cannot see itself, nor any patch of its own face.
  for (uint32_t i = 0; i < F.rows; ++i)
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) EXPECT_NE(F.column[k] / 16, i / 16);
}

TEST(FormFactors, UnitCubeFacesMatchAnalyticValues) {
  Builder b = insideCube(1);
  const uint32_t R = 1u << 18;
  SparseMatrix F = computeFormFactors(b.scene, b.patches, withRays(R));
  expectWellFormed(F, 6);
  double worst = 0;
  for (uint32_t i = 0; i < 6; ++i) {
    EXPECT_EQ(at(F, i, i), 0.0f);
    for (uint32_t j = 0; j < 6; ++j) {
      if (i == j) continue;
      bool opposite = i / 2 == j / 2;
      double expected = opposite ? kOpposite : kAdjacent;
      EXPECT_NEAR(at(F, i, j), expected, fourSigma(expected, R)) << i << " -> " << j;
      worst = std::max(worst, std::fabs(at(F, i, j) - expected));
    }
    EXPECT_NEAR(F.rowSum(i), 1.0, 1e-6);
  }
  std::cout << "unit cube, " << R << " rays per face: worst |F - analytic| = " << worst << " (4 sigma "
            << fourSigma(kAdjacent, R) << ")\n";
  RecordProperty("worst_abs_error", std::to_string(worst));
}

TEST(FormFactors, StratifiedSamples) {
  // Direction coordinates: every elementary interval of area 1/R holds exactly one of R = 2^k
  // points ((0,2)-sequence); position coordinates: exactly 4 of them in every interval of area
  // 4/R ((2,2)-sequence).
  for (uint32_t seed : {1u, 99u})
    for (uint32_t patch : {0u, 12345u})
      for (int k = 4; k <= 10; k += 3) {
        const uint32_t R = 1u << k;
        std::vector<glm::vec4> u;
        for (uint32_t r = 0; r < R; ++r) u.push_back(detail::rayCoordinates(seed, patch, r));
        for (int pair = 0; pair < 2; ++pair) {
          const int t = pair == 0 ? 0 : 2, bits = k - t;
          for (int a = 0; a <= bits; ++a) {
            std::vector<int> count(size_t(1) << bits, 0);
            for (const glm::vec4& p : u) {
              float x = pair == 0 ? p.x : p.z, y = pair == 0 ? p.y : p.w;
              ASSERT_TRUE(x >= 0 && x < 1 && y >= 0 && y < 1);
              uint32_t cx = uint32_t(x * float(1u << a)), cy = uint32_t(y * float(1u << (bits - a)));
              ++count[(size_t(cx) << (bits - a)) | cy];
            }
            for (int c : count)
              ASSERT_EQ(c, 1 << t) << "seed " << seed << " patch " << patch << " R " << R << " pair " << pair;
          }
        }
      }
  // Other seeds and patches get other points.
  EXPECT_NE(detail::rayCoordinates(1, 0, 5), detail::rayCoordinates(2, 0, 5));
  EXPECT_NE(detail::rayCoordinates(1, 0, 5), detail::rayCoordinates(1, 1, 5));
}

TEST(FormFactors, NoiseBelowMonteCarlo) {
  // Over 40 seeds, F between two faces of the unit cube scatters around the analytic value with
  // well under the binomial (plain Monte Carlo) deviation, and without bias.
  Builder b = insideCube(1);
  const uint32_t R = 1024;
  const int seeds = 40;
  double s1 = 0, s2 = 0;
  for (int seed = 0; seed < seeds; ++seed) {
    SparseMatrix F = computeFormFactors(b.scene, b.patches, withRays(R, 1000 + seed));
    double f = at(F, 0, 2);  // -x -> -y, adjacent
    s1 += f;
    s2 += f * f;
  }
  double mean = s1 / seeds, sd = std::sqrt(std::max(0.0, s2 / seeds - mean * mean));
  double binomial = std::sqrt(kAdjacent * (1 - kAdjacent) / R);
  std::cout << "F(adjacent faces), " << R << " rays, " << seeds << " seeds: mean " << mean << " sd " << sd
            << " (binomial " << binomial << ")\n";
  EXPECT_LT(sd, 0.6 * binomial);
  EXPECT_GT(sd, 0.0);
  EXPECT_NEAR(mean, kAdjacent, 4 * binomial / std::sqrt(double(seeds)));
  RecordProperty("sd_over_binomial", std::to_string(sd / binomial));
}

TEST(FormFactors, ReciprocityErrorShrinksWithRays) {
  Builder b = insideCube(4);
  FormFactorStats coarse, fine;
  computeFormFactors(b.scene, b.patches, withRays(256), {}, &coarse);
  computeFormFactors(b.scene, b.patches, withRays(4096), {}, &fine);
  std::cout << "reciprocity error: R=256 " << coarse.reciprocityError << ", R=4096 " << fine.reciprocityError
            << "\n";
  EXPECT_GT(coarse.reciprocityError, 0.0);
  EXPECT_LT(fine.reciprocityError, 0.08);
  // Monte Carlo error falls as 1/sqrt(R): 16 x the rays, about 1/4 of the error.
  EXPECT_LT(fine.reciprocityError, 0.5 * coarse.reciprocityError);
  RecordProperty("reciprocity_256", std::to_string(coarse.reciprocityError));
  RecordProperty("reciprocity_4096", std::to_string(fine.reciprocityError));
}

TEST(FormFactors, StatsOfAHandMadeMatrix) {
  // Two patches of areas 1 and 2: A0 F01 = 0.5, A1 F10 = 2 * 0.2 = 0.4 -> |0.1| twice over
  // (0.5 + 0.4) twice; row sums 0.5 + 0.25 self and 0.2.
  PatchSet ps;
  ps.patches.resize(2);
  ps.patches[0].area = 1;
  ps.patches[1].area = 2;
  SparseMatrix F;
  F.rows = F.cols = 2;
  F.rowStart = {0, 2, 3};
  F.column = {0, 1, 0};
  F.value = {0.25f, 0.5f, 0.2f};
  FormFactorStats st = formFactorStats(F, ps);
  EXPECT_NEAR(st.rowSumMin, 0.2, 1e-7);
  EXPECT_NEAR(st.rowSumMax, 0.75, 1e-7);
  EXPECT_NEAR(st.rowSumMean, 0.475, 1e-7);
  // Pairs (0,0): 0 / 0.5; (0,1) and (1,0): 0.1 / 0.9 each.
  EXPECT_NEAR(st.reciprocityError, 0.2 / 2.3, 1e-7);
  F.column[2] = 7;
  EXPECT_THROW(formFactorStats(F, ps), Error);
  ps.patches.resize(3);
  EXPECT_THROW(formFactorStats(F, ps), Error);
}

TEST(FormFactors, TouchingPatchesAreFinite) {
  // Many small patches meeting at the cube's edges and corners: the largest entries are the
  // neighbours across an edge, and they stay finite and below the cell's row sum.
  Builder b = insideCube(8);
  SparseMatrix F = computeFormFactors(b.scene, b.patches, withRays(1024));
  expectWellFormed(F, 384);
  // Cell (0,0) of face -x touches cell (0,0) of face -y along an edge: for small equal squares
  // sharing an edge at 90 degrees F is 0.20004, the same as for the unit squares.
  // Face -x cells: a (along Y), b (along Z); face -y cells: a along Z, b along X. The corner cell
  // at y=0, z=0 of face -x is index 0; of face -y (at z=0, x=0) it is 2*64 + 0.
  EXPECT_NEAR(at(F, 0, 128), kAdjacent, fourSigma(kAdjacent, 1024));
  for (uint32_t i = 0; i < F.rows; ++i) EXPECT_NEAR(F.rowSum(i), 1.0, 1e-6);
}

TEST(FormFactors, DeterministicAcrossThreadCounts) {
  Builder b = insideCube(6);
  SparseMatrix a = computeFormFactors(b.scene, b.patches, withRays(512, 7, 1));
  SparseMatrix c = computeFormFactors(b.scene, b.patches, withRays(512, 7, 2));
  SparseMatrix d = computeFormFactors(b.scene, b.patches, withRays(512, 8, 2));
  EXPECT_EQ(a.rowStart, c.rowStart);
  EXPECT_EQ(a.column, c.column);
  EXPECT_EQ(a.value, c.value);  // bit-identical
  EXPECT_NE(a.value, d.value);  // another seed gives other samples
  // ... of the same quantity.
  for (uint32_t i = 0; i < a.rows; ++i)
    for (uint32_t j : {0u, 50u, 100u, 150u})
      EXPECT_NEAR(at(a, i, j), at(d, i, j), 4 * fourSigma(std::max(at(a, i, j), 1e-3f), 512));
}

TEST(FormFactors, ScaleInvariant) {
  Builder unit = insideCube(4, 1.0f);
  SparseMatrix F = computeFormFactors(unit.scene, unit.patches, withRays(1024));
  for (float scale : {1e-3f, 1e3f}) {
    Builder b = insideCube(4, scale);
    EXPECT_NEAR(b.patches.patchSize, scale * unit.patches.patchSize, 1e-6 * scale);
    SparseMatrix G = computeFormFactors(b.scene, b.patches, withRays(1024));
    expectWellFormed(G, 96);
    // Only float rounding differs, so at most a few rays per row may land elsewhere.
    double maxDiff = 0;
    uint64_t differing = 0;
    for (uint32_t i = 0; i < 96; ++i) {
      EXPECT_NEAR(G.rowSum(i), 1.0, 1e-6);
      for (uint32_t j = 0; j < 96; ++j) {
        double d = std::fabs(at(F, i, j) - at(G, i, j));
        maxDiff = std::max(maxDiff, d);
        differing += d > 0;
      }
    }
    std::cout << "scale " << scale << ": max |dF| = " << maxDiff << ", " << differing << " entries differ\n";
    EXPECT_LE(maxDiff, 4.0 / 1024 + 1e-7) << "scale " << scale;
  }
}

TEST(FormFactors, OpenQuadSeesNothing) {
  Builder b;
  b.quadGrid({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 3, false);
  b.finish();
  FormFactorStats st;
  SparseMatrix F = computeFormFactors(b.scene, b.patches, withRays(64), {}, &st);
  expectWellFormed(F, 9);
  EXPECT_EQ(F.nonZeros(), 0u);
  EXPECT_EQ(st.rowSumMax, 0.0);
  EXPECT_EQ(st.reciprocityError, 0.0);
}

TEST(FormFactors, BadOptionsThrow) {
  Builder b = insideCube(1);
  auto expectError = [&](const PatchSet& ps, const FormFactorOptions& o, const std::string& fragment) {
    try {
      computeFormFactors(b.scene, ps, o);
      ADD_FAILURE() << "no error for " << fragment;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expectError(b.patches, withRays(15), "raysPerPatch 15");
  expectError(b.patches, withRays((1u << 20) + 1), "raysPerPatch 1048577");
  PatchSet empty;
  expectError(empty, withRays(64), "no patches");
  PatchSet ps = b.patches;
  ps.patchSize = 0;
  expectError(ps, withRays(64), "patch size");
  ps = b.patches;
  ps.patchSize = NAN;
  expectError(ps, withRays(64), "patch size");
  ps = b.patches;
  ps.trianglePatch.pop_back();
  expectError(ps, withRays(64), "trianglePatch has 11 entries for 12");
  ps = b.patches;
  ps.trianglePatch[3] = 99;
  expectError(ps, withRays(64), "render triangle 3 maps to patch 99");
  ps = b.patches;
  ps.patches[2].triangleCount = 100;
  expectError(ps, withRays(64), "patch 2 has a triangle range");
  ps = b.patches;
  ps.patches[4].area = 0;
  expectError(ps, withRays(64), "patch 4 has area");
  ps = b.patches;
  std::swap(ps.triangles[0], ps.triangles[5]);
  expectError(ps, withRays(64), "patch 0 lists render triangle 5");
  // A patch set of another mesh.
  Builder other = insideCube(2);
  expectError(other.patches, withRays(64), "trianglePatch has 48 entries for 12");
}

TEST(FormFactors, ProgressAndCancel) {
  Builder b = insideCube(4);
  int reports = 0;
  double last = -1;
  bool monotone = true;
  std::mutex m;
  Progress p;
  p.report = [&](const std::string& stage, double f) {
    std::lock_guard lock(m);
    EXPECT_EQ(stage, "form factors");
    monotone = monotone && f >= last;
    last = f;
    ++reports;
  };
  computeFormFactors(b.scene, b.patches, withRays(64, 1, 1), p);
  EXPECT_TRUE(monotone);  // one thread: in order
  EXPECT_EQ(last, 1.0);
  EXPECT_GE(reports, 3);
  EXPECT_LE(reports, 300);

  std::atomic<bool> cancel{true};
  p.cancel = &cancel;
  EXPECT_THROW(computeFormFactors(b.scene, b.patches, withRays(64), p), Cancelled);

  // Cancelled from a worker thread while tracing: it stops early.
  cancel = false;
  reports = 0;
  Progress q;
  q.cancel = &cancel;
  q.report = [&](const std::string&, double f) {
    std::lock_guard lock(m);
    ++reports;
    if (f > 0) cancel = true;
  };
  Builder big = insideCube(8);
  EXPECT_THROW(computeFormFactors(big.scene, big.patches, withRays(256, 1, 2), q), Cancelled);
  EXPECT_LT(reports, 20);
}

namespace {

double cpuSeconds() {  // of all threads of this process
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace

// Speed on Sponza with a crude grouping (32 consecutive triangles per patch, about 8k patches),
// since buildPatches is tested elsewhere: 1024 rays per patch.
TEST(FormFactors, SponzaSpeed) {
  std::string path = test::sharedPath("content/sponza/Sponza.gltf");
  if (path.empty()) GTEST_SKIP() << "../shared/content/sponza/Sponza.gltf not found";
  scene::Scene s = scene::loadScene(path);
  PatchSet ps;
  const uint32_t group = 32;
  const uint32_t triangles = uint32_t(s.triangleCount());
  ps.trianglePatch.resize(triangles);
  double total = 0;
  for (uint32_t first = 0; first < triangles; first += group) {
    Patch p;
    p.firstTriangle = first;
    p.triangleCount = std::min(group, triangles - first);
    glm::dvec3 normal(0), centre(0);
    double area = 0;
    for (uint32_t t = first; t < first + p.triangleCount; ++t) {
      ps.triangles.push_back(t);
      ps.trianglePatch[t] = uint32_t(ps.patches.size());
      glm::dvec3 a = s.vertices[s.indices[3 * t]].position, b = s.vertices[s.indices[3 * t + 1]].position,
                 c = s.vertices[s.indices[3 * t + 2]].position;
      glm::dvec3 cr = glm::cross(b - a, c - a);
      area += 0.5 * glm::length(cr);
      normal += cr;
      centre += 0.5 * glm::length(cr) * (a + b + c) / 3.0;
    }
    if (glm::length(normal) < 1e-12) normal = {0, 1, 0};  // mixed orientations: any normal will do here
    p.area = float(area);
    p.centre = glm::vec3(centre / area);
    p.normal = glm::vec3(glm::normalize(normal));
    total += area;
    ps.patches.push_back(p);
  }
  ps.patchSize = float(std::sqrt(total / double(ps.patches.size())));
  FormFactorStats st;
  double cpuStart = cpuSeconds();
  SparseMatrix F = computeFormFactors(s, ps, withRays(1024), {}, &st);
  double cpu = cpuSeconds() - cpuStart;
  double raysPerSecond = double(st.rays) / st.seconds;
  // CPU time as well: on a shared machine the wall time depends on the other jobs.
  std::cout << "Sponza: " << triangles << " triangles, " << ps.size() << " patches, " << st.rays
            << " rays in " << st.seconds << " s = " << raysPerSecond / 1e6 << " M rays/s (" << cpu
            << " CPU s, " << double(st.rays) / cpu / 1e6 << " M rays per CPU second); nnz " << F.nonZeros()
            << " (" << double(F.nonZeros()) / ps.size() << " per row); row sums " << st.rowSumMin << " .. "
            << st.rowSumMax << " mean " << st.rowSumMean << "; reciprocity error " << st.reciprocityError
            << "\n";
  RecordProperty("rays_per_second", std::to_string(raysPerSecond));
  RecordProperty("seconds", std::to_string(st.seconds));
  RecordProperty("cpu_seconds", std::to_string(cpu));
  EXPECT_EQ(F.rows, ps.size());
  EXPECT_LE(st.rowSumMax, 1.0 + 1e-6);
  EXPECT_GT(st.rowSumMean, 0.3);  // the atrium is open to the sky, but most rays hit something
  for (float v : F.value) ASSERT_TRUE(std::isfinite(v) && v > 0 && v <= 1);
  EXPECT_LT(st.seconds, 60.0);

  // The same F with one and with two threads on a large BVH with alpha-tested geometry.
  SparseMatrix one = computeFormFactors(s, ps, withRays(64, 3, 1));
  SparseMatrix two = computeFormFactors(s, ps, withRays(64, 3, 2));
  EXPECT_EQ(one.rowStart, two.rowStart);
  EXPECT_EQ(one.column, two.column);
  EXPECT_EQ(one.value, two.value);
}

