// The error of block compression: the compressed indirect light on the transport matrix of a
// synthetic closed box, exact row sums, block dropping within its budget, the error measures,
// and the first bounce outside the matrix.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

#include "engine/bake/compression.h"
#include "engine/bake/reference.h"
#include "engine/bake/transport.h"
#include "engine/error.h"
#include "tests/gi/compression_test.h"

using namespace bounce;
using namespace bounce::bake;

TEST(Compression, IndirectLightErrorOnClosedBox) {
  // The bound of the format: codes carry the entry, the per-block maps (t^2 and t terms) and
  // the row and column colour factors and each block row's chroma its colour. Measured at 864
  // patches (block8 / block16), mean / max: mild colours 0.03 / 0.27 % and 0.03 / 0.28 % for
  // random B0, 0.13 / 0.61 % and 0.17 / 0.83 % for a point light; saturated Cornell walls
  // 0.07 / 0.62 % and 0.08 / 0.61 % (random), 0.37 / 1.9 % and 0.46 / 2.6 % (point light); the
  // chroma bytes cost these well-factored boxes 0.03-0.06 points for the point light and win
  // 0.25-0.6 points where colour follows the receiver (Cornell Box, Sponza). Bounds: mean <
  // 0.5 % and max < 2 % (mild), mean < 1 % and max < 5 % (saturated).
  struct Bound {
    bool saturated;
    double mean, max;
  };
  for (const Bound& bound : {Bound{false, 0.005, 0.02}, Bound{true, 0.01, 0.05}}) {
    const Box box = closedBox(12, bound.saturated);
    const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2)[0];
    for (uint32_t b : {8u, 16u}) {
      const CompressedMatrix c = compressMatrix(T, b, 2);
      // block16 (the default) at least 10x smaller; block8 (3 + 16 + 2 words per 64 entries and a
      // block column, plus 32 bytes of colour factors per patch) about 8.5x at this size.
      EXPECT_GE(double(T.bytes()) / double(c.bytes()), b == 16 ? 10.0 : 8.3);
      for (int input = 0; input < 2; ++input) {
        const CompressionError e =
            measureCompressionError(c, T, {input ? lightInput(box) : randomVector(T.n, 6)});
        const char* name = input ? "point light" : "random";
        std::printf("box %u patches, %s, block%u, %s B0: mean %.3f %%, max %.3f %%\n", T.n,
                    bound.saturated ? "saturated" : "mild", b, name, 100 * e.mean, 100 * e.max);
        EXPECT_LT(e.mean, bound.mean) << name << ", block" << b;
        EXPECT_LT(e.max, bound.max) << name << ", block" << b;
        EXPECT_GT(e.mean, 0.0);
      }
    }
  }
}

TEST(Compression, EveryRowSumIsExact) {
  // Each row's colour factor is fitted last so that the decoded row sums are the exact ones,
  // per channel: a uniform input (a furnace) is exact, whatever the blocks' quantisation, and
  // with dropped blocks too.
  const Box box = closedBox(8, true);
  const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2)[0];
  const std::vector<glm::vec3> ones(T.n, glm::vec3(1.0f));
  const std::vector<glm::dvec3> exact = multiply(T, ones);
  for (uint32_t b : {8u, 16u})
    for (double budget : {0.0, 0.01}) {
      const CompressedMatrix c = compressMatrix(T, b, 2, budget);
      const std::vector<glm::dvec3> y = multiply(c, ones);
      for (uint32_t i = 0; i < T.n; ++i)
        for (int ch = 0; ch < 3; ++ch)
          ASSERT_NEAR(y[i][ch], exact[i][ch], 2e-6 * exact[i][ch])
              << "block" << b << " budget " << budget << " row " << i;
    }
}

TEST(Compression, DropBudgetBoundsTheDroppedLight) {
  // A matrix whose light falls off away from the diagonal: far blocks carry little of a row's
  // light, so a budget drops them; no row's dropped blocks carry more than the budget of its
  // light, and for any input a row's error stays within budget x row sum x largest input (plus
  // the quantisation's).
  const uint32_t n = 160;
  DenseRGB m = zeroMatrix(n);
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) {
      const float d = float(i > j ? i - j : j - i);
      set(m, i, j, glm::vec3(1.0f, 0.8f, 0.6f) * (std::exp(-d / 6.0f) + 1e-4f));
    }
  const std::vector<glm::vec3> ones(n, glm::vec3(1.0f));
  const std::vector<glm::dvec3> rowSum = multiply(m, ones);
  const CompressedMatrix all = compressMatrix(m, 16, 2, 0.0);
  EXPECT_EQ(all.blockCount(), uint64_t(all.blockRows) * all.blockRows);  // budget 0 keeps every block
  for (double budget : {0.001, 0.01, kMaxDropBudget}) {
    const CompressedMatrix c = compressMatrix(m, 16, 2, budget);
    EXPECT_LT(c.blockCount(), all.blockCount()) << budget;
    std::vector<char> stored(size_t(c.blockRows) * c.blockRows, 0);
    for (uint32_t br = 0; br < c.blockRows; ++br)
      for (uint32_t k = c.blockRowStart[br]; k < c.blockRowStart[br + 1]; ++k)
        stored[size_t(br) * c.blockRows + c.blockColumn[k]] = 1;
    for (uint32_t i = 0; i < n; ++i) {
      double dropped = 0, sum = 0;
      for (uint32_t j = 0; j < n; ++j) {
        const double v = (m.at(0, i, j) + m.at(1, i, j) + m.at(2, i, j)) / 3;
        sum += v;
        if (!stored[size_t(i / 16) * c.blockRows + j / 16]) dropped += v;
      }
      ASSERT_LE(dropped, budget * sum * (1 + 1e-9)) << "row " << i << ", budget " << budget;
    }
    for (uint32_t seed : {3u, 4u}) {
      const std::vector<glm::vec3> x = randomVector(n, seed);
      const std::vector<glm::dvec3> y = multiply(c, x), exact = multiply(m, x);
      for (uint32_t i = 0; i < n; ++i)
        for (int ch = 0; ch < 3; ++ch)
          ASSERT_LE(std::abs(y[i][ch] - exact[i][ch]), budget * rowSum[i][ch] + 0.01 * exact[i][ch])
              << "row " << i << ", budget " << budget;
    }
  }
  for (double bad : {-1e-3, kMaxDropBudget * 1.5, double(NAN)}) {
    EXPECT_THROW(compressMatrix(m, 16, 2, bad), Error) << bad;
    EXPECT_THROW(checkDropBudget(bad, "test"), Error) << bad;
  }
}

TEST(Compression, ErrorMeasureFollowsItsDefinition) {
  // A 2 x 2 matrix whose compression is exact except for a known entry.
  DenseRGB exact = zeroMatrix(2);
  set(exact, 0, 0, glm::vec3(1.0f));
  set(exact, 1, 1, glm::vec3(1.0f));
  const CompressedMatrix c = compressMatrix(exact, 8, 1);
  const std::vector<glm::vec3> x = {glm::vec3(1.0f), glm::vec3(1.0f)};
  EXPECT_EQ(measureCompressionError(c, exact, {x}).max, 0.0);
  DenseRGB other = exact;
  set(other, 1, 1, glm::vec3(1.25f));  // y_1 = 3.75 exact, 3 compressed: e = 0.75 / 3.75
  const CompressionError e = measureCompressionError(c, other, {x});
  EXPECT_NEAR(e.max, 0.2, 1e-6);
  EXPECT_NEAR(e.mean, 0.1, 1e-6);
  // A patch far darker than the mean is measured against 1e-3 of the mean.
  DenseRGB dark = exact;
  set(dark, 1, 1, glm::vec3(1e-9f));
  const CompressedMatrix cd = compressMatrix(dark, 8, 1);
  EXPECT_LT(measureCompressionError(cd, dark, {x}).max, 1e-3);
  // meanLit counts only the patches with at least 1 % of the mean light: here patch 0.
  const CompressionError ed = measureCompressionError(c, dark, {x});
  EXPECT_DOUBLE_EQ(ed.litShare, 0.5);
  EXPECT_DOUBLE_EQ(ed.meanLit, 0.0);  // patch 0 is exact; patch 1 (1e-9 of the light) is not counted
  EXPECT_GT(ed.mean, 0.0);
  EXPECT_THROW(measureCompressionError(c, zeroMatrix(3), {x}), Error);
}

TEST(Compression, MergedErrorsEqualOneMeasureOfAllInputs) {
  // The bench measures each input alone and merges: the same numbers as one measure of both.
  const Box box = closedBox(6, true);
  const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2)[0];
  const CompressedMatrix c = compressMatrix(T, 16, 2);
  const std::vector<glm::vec3> a = lightInput(box), r = randomVector(T.n, 9);
  const CompressionError both = measureCompressionError(c, T, {a, r});
  const CompressionError merged =
      mergeCompressionErrors({measureCompressionError(c, T, {a}), measureCompressionError(c, T, {r})});
  EXPECT_EQ(merged.samples, 2u * T.n);
  EXPECT_NEAR(merged.mean, both.mean, 1e-12);
  EXPECT_EQ(merged.max, both.max);
  EXPECT_NEAR(merged.energy, both.energy, 1e-12);
  EXPECT_NEAR(merged.meanLit, both.meanLit, 1e-12);
  EXPECT_NEAR(merged.litShare, both.litShare, 1e-12);
  EXPECT_GT(both.mean, 0.0);
}

// The first bounce outside the matrix: auto separates where F's entries (8 bytes) weigh at
// most a quarter of T's non-zero blocks and K > 1; T - F clamps at 0; T x = the blocks' part
// plus F x.
TEST(Compression, FirstBounceOutsideTheMatrix) {
  const uint32_t n = 64;
  const DenseRGB T = randomDense(n, 5);  // every 16 x 16 block non-zero: 16 blocks of 288 bytes (on the GPU)
  SparseMatrix F;
  F.rows = F.cols = n;
  F.rowStart.push_back(0);
  for (uint32_t i = 0; i < n; ++i) {
    F.column.push_back((i * 7) % n);
    F.value.push_back(0.5f * T.at(0, i, (i * 7) % n));
    F.rowStart.push_back(F.value.size());
  }
  EXPECT_TRUE(separatesFirstBounce(FirstBounce::Auto, kInfiniteBounces, F, T, 16));  // 512 <= 1152 bytes
  EXPECT_FALSE(separatesFirstBounce(FirstBounce::Auto, 1, F, T, 16));                // K = 1: T is F
  EXPECT_FALSE(separatesFirstBounce(FirstBounce::InMatrix, 3, F, T, 16));
  EXPECT_TRUE(separatesFirstBounce(FirstBounce::Separate, 1, F, T, 16));
  SparseMatrix dense = F;  // three entries a row: 1536 bytes, more than a quarter
  dense.column.clear(), dense.value.clear(), dense.rowStart.assign(1, 0);
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t k = 0; k < 3; ++k) dense.column.push_back(k * 20 + i % 20), dense.value.push_back(0.0f);
    dense.rowStart.push_back(dense.value.size());
  }
  EXPECT_FALSE(separatesFirstBounce(FirstBounce::Auto, 3, dense, T, 16));

  DenseRGB rest = T;
  subtractFirstBounce(rest, F);
  SparseMatrix big = F;  // more than the entry: clamped at 0, never negative
  for (float& v : big.value) v *= 4.0f;
  DenseRGB clamped = T;
  subtractFirstBounce(clamped, big);
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t j = (i * 7) % n;
    EXPECT_FLOAT_EQ(rest.at(0, i, j), T.at(0, i, j) - F.value[i]);
    EXPECT_GE(clamped.at(1, i, j), 0.0f);
  }
  CompressedMatrix c = compressMatrix(rest, 16);
  c.firstBounceSeparate = true;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec3> x(n);
  for (glm::vec3& v : x) v = {u(rng), u(rng), u(rng)};
  const std::vector<glm::dvec3> blocks = multiply(c, x), all = multiplyTransport(c, F, x);
  for (uint32_t i = 0; i < n; ++i)
    EXPECT_NEAR(all[i].x - blocks[i].x, double(F.value[i]) * x[(i * 7) % n].x, 1e-9) << i;
  EXPECT_LT(measureCompressionError(c, T, {x}, &F).mean, 0.02);
  EXPECT_THROW(measureCompressionError(c, T, {x}), Error);  // the first bounce is needed
  SparseMatrix wrong = F;
  wrong.rows = n - 1;
  EXPECT_THROW(multiplyTransport(c, wrong, x), Error);
  EXPECT_EQ(firstBounceBytes(c, F), 8u * n + 4u * (n + 1));
  EXPECT_EQ(storedBytes(c, F), c.bytes() + firstBounceBytes(c, F));
  // The helper the bake uses: T - F in place, the flag set, light within the same bound.
  DenseRGB inPlace = T;
  const CompressedMatrix h = compressWithoutFirstBounce(inPlace, F, 16);
  EXPECT_TRUE(h.firstBounceSeparate);
  EXPECT_EQ(inPlace.channel[0], rest.channel[0]);
  EXPECT_LT(measureCompressionError(h, T, {x}, &F).mean, 0.02);
  EXPECT_EQ(parseFirstBounce("in-matrix"), FirstBounce::InMatrix);
  EXPECT_THROW(parseFirstBounce("both"), Error);
}

// Numbers for the report (not run by default): --gtest_also_run_disabled_tests.
TEST(Compression, DISABLED_LargeBox) {
  for (bool saturated : {true, false}) {
    const Box box = closedBox(26, saturated);
    TransportStats stats;
    const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2, {}, &stats)[0];
    std::vector<glm::vec3> spot(T.n, glm::vec3(0.0f));
    spot[T.n / 3] = glm::vec3(10.0f);
    for (uint32_t b : {8u, 16u}) {
      const CompressedMatrix c = compressMatrix(T, b, 2);
      std::printf("box %u patches (%s), block%u: %.2fx smaller\n", T.n, saturated ? "saturated" : "mild", b,
                  double(T.bytes()) / double(c.bytes()));
      const char* names[3] = {"random", "light", "spot"};
      const std::vector<glm::vec3> inputs[3] = {randomVector(T.n, 6), lightInput(box), spot};
      for (int k = 0; k < 3; ++k) {
        const CompressionError e = measureCompressionError(c, T, {inputs[k]});
        std::printf("  %-6s B0: mean %.3f %%, max %.3f %%\n", names[k], 100 * e.mean, 100 * e.max);
      }
    }
  }
}

