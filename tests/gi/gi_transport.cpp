// The transport matrices (finite K and infinite bounces) and the double-precision CPU
// reference, on synthetic form-factor matrices: closed furnaces against the analytic series,
// the matrices against the reference on random inputs, the edge cases (zero albedo, empty
// rows, a singular closed box with albedo 1) and every bad argument.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "engine/bake/reference.h"
#include "engine/bake/transport.h"
#include "engine/error.h"

using namespace bounce;
using namespace bounce::bake;

namespace {

// Builds a CSR matrix from dense rows (zeros dropped).
SparseMatrix fromDense(uint32_t n, const std::vector<double>& dense) {
  SparseMatrix F;
  F.rows = F.cols = n;
  F.rowStart.push_back(0);
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < n; ++j)
      if (dense[size_t(i) * n + j] != 0) {
        F.column.push_back(j);
        F.value.push_back(float(dense[size_t(i) * n + j]));
      }
    F.rowStart.push_back(F.value.size());
  }
  return F;
}

SparseMatrix uniformF(uint32_t n) {
  return fromDense(n, std::vector<double>(size_t(n) * n, 1.0 / n));  // 1/64: exact in float
}

// Random sparse rows: about `density` of the columns, each row summing to a value drawn from
// [sumLow, sumHigh] (sumLow = sumHigh = 1: a closed scene). Rows listed in `emptyRows` and
// their columns are zero (patches that see nothing and nobody sees).
SparseMatrix randomF(uint32_t n, double density, uint32_t seed, double sumLow = 0.8, double sumHigh = 1.0,
                     const std::vector<uint32_t>& emptyRows = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<char> empty(n, 0);
  for (uint32_t r : emptyRows) empty[r] = 1;
  SparseMatrix F;
  F.rows = F.cols = n;
  F.rowStart.push_back(0);
  std::vector<uint32_t> columns;
  for (uint32_t i = 0; i < n; ++i) {
    columns.clear();
    if (!empty[i]) {
      const uint32_t count = std::max<uint32_t>(1, uint32_t(density * n * (0.5 + u(rng))));
      for (uint32_t k = 0; k < count; ++k) {
        const uint32_t j = uint32_t(u(rng) * n) % n;
        if (!empty[j]) columns.push_back(j);
      }
      std::sort(columns.begin(), columns.end());
      columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
    }
    std::vector<double> w(columns.size());
    double sum = 0;
    for (double& x : w) sum += (x = 0.05 + u(rng));
    const double target = sumLow + (sumHigh - sumLow) * u(rng);
    for (size_t k = 0; k < columns.size(); ++k) {
      F.column.push_back(columns[k]);
      F.value.push_back(float(w[k] / sum * target));
    }
    F.rowStart.push_back(F.value.size());
  }
  return F;
}

std::vector<glm::vec3> randomColours(uint32_t n, float low, float high, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(low, high);
  std::vector<glm::vec3> v(n);
  for (auto& x : v) x = glm::vec3(u(rng), u(rng), u(rng));
  return v;
}

// The largest per-patch relative difference |a_i - b_i|_1 / |b_i|_1.
double maxRelative(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const glm::dvec3 d = glm::abs(a[i] - b[i]);
    const double ref = std::abs(b[i].x) + std::abs(b[i].y) + std::abs(b[i].z);
    worst = std::max(worst, (d.x + d.y + d.z) / std::max(ref, 1e-300));
  }
  return worst;
}

// sum_k rho^k for k = 0..K (the total radiosity of a furnace with emission 1), or 1/(1-rho).
double furnaceTotal(double rho, int K) {
  return K == kInfiniteBounces ? 1.0 / (1.0 - rho) : (1.0 - std::pow(rho, K + 1)) / (1.0 - rho);
}

double largest(const glm::dvec3& v) { return std::max({v.x, v.y, v.z}); }

std::string bouncesLabel(int K) { return "K = " + bouncesName(K); }

const std::vector<int> kFurnaceBounces = {1, 2, 3, 8, 16, kInfiniteBounces};
// Per-channel emission: a channel mix-up changes the answer.
const glm::dvec3 kEmission(1.0, 0.5, 2.0);

void checkFurnaceTransport(const SparseMatrix& F, const char* name) {
  const std::vector<glm::vec3> B0(F.rows, glm::vec3(kEmission));
  for (float rho : {0.5f, 0.9f, 0.99f, 0.999f}) {
    const std::vector<glm::vec3> albedo(F.rows, glm::vec3(rho));
    const std::vector<DenseRGB> T = transportMatrices(F, albedo, kFurnaceBounces, 2);
    ASSERT_EQ(T.size(), kFurnaceBounces.size());
    for (size_t m = 0; m < T.size(); ++m) {
      const std::vector<glm::dvec3> H = multiply(T[m], B0);
      double worst = 0;
      for (uint32_t i = 0; i < F.rows; ++i) {
        const glm::dvec3 B = kEmission + double(rho) * H[i];
        const glm::dvec3 expected = kEmission * furnaceTotal(rho, kFurnaceBounces[m]);
        worst = std::max(worst, largest(glm::abs(B - expected) / expected));
      }
      EXPECT_LT(worst, 1e-3) << name << ", rho = " << rho << ", " << bouncesLabel(kFurnaceBounces[m]);
    }
  }
}

void checkFurnaceReference(const SparseMatrix& F, const char* name) {
  const std::vector<glm::vec3> B0(F.rows, glm::vec3(kEmission));
  for (float rho : {0.5f, 0.9f, 0.99f, 0.999f}) {
    const std::vector<glm::vec3> albedo(F.rows, glm::vec3(rho));
    for (int K : kFurnaceBounces) {
      ReferenceStats stats;
      const std::vector<glm::dvec3> H = referenceIndirect(F, albedo, B0, K, 1e-13, 1000000, &stats);
      double worst = 0;
      for (uint32_t i = 0; i < F.rows; ++i) {
        const glm::dvec3 B = kEmission + double(rho) * H[i];
        const glm::dvec3 expected = kEmission * furnaceTotal(rho, K);
        worst = std::max(worst, largest(glm::abs(B - expected) / expected));
      }
      // The float form factors are the only error: rows sum to 1 within ~1e-7.
      EXPECT_LT(worst, 1e-3) << name << ", rho = " << rho << ", " << bouncesLabel(K);
      if (K == kInfiniteBounces) {
        EXPECT_LT(stats.lastChange, 1e-13);
      }
    }
  }
}

}  // namespace

TEST(Transport, FurnaceUniformFormFactors) { checkFurnaceTransport(uniformF(64), "uniform 1/64"); }

TEST(Transport, FurnaceRandomStochasticFormFactors) {
  checkFurnaceTransport(randomF(300, 0.1, 7, 1.0, 1.0), "random stochastic");
}

TEST(Reference, FurnaceUniformFormFactors) { checkFurnaceReference(uniformF(64), "uniform 1/64"); }

TEST(Reference, FurnaceRandomStochasticFormFactors) {
  checkFurnaceReference(randomF(300, 0.1, 7, 1.0, 1.0), "random stochastic");
}

TEST(Transport, FurnacePerChannelAlbedo) {
  // Each channel its own albedo: the infinite bounces of 0.999 and the K = 3 of 0.5 in one call.
  const SparseMatrix F = randomF(200, 0.2, 3, 1.0, 1.0);
  const glm::dvec3 rho(0.5, 0.9, 0.999);
  const std::vector<glm::vec3> albedo(F.rows, glm::vec3(rho)), B0(F.rows, glm::vec3(kEmission));
  const std::vector<DenseRGB> T = transportMatrices(F, albedo, {3, kInfiniteBounces}, 2);
  for (int m = 0; m < 2; ++m) {
    const int K = m == 0 ? 3 : kInfiniteBounces;
    const std::vector<glm::dvec3> H = multiply(T[m], B0);
    for (int c = 0; c < 3; ++c) {
      const double expected = kEmission[c] * furnaceTotal(glm::vec3(rho)[c], K);
      EXPECT_NEAR((kEmission[c] + glm::vec3(rho)[c] * H[17][c]) / expected, 1.0, 1e-3)
          << "channel " << c << ", " << bouncesLabel(K);
    }
  }
}

TEST(Transport, MatchesReferenceOnRandomInputs) {
  // Sparse (CSR product chain) and dense (sgemm chain) form factors; sizes not multiples of
  // the 32-column panels.
  struct Case {
    uint32_t n;
    double density;
  };
  for (const Case& cs : {Case{301, 0.08}, Case{150, 0.6}}) {
    const SparseMatrix F = randomF(cs.n, cs.density, cs.n);
    const std::vector<glm::vec3> albedo = randomColours(cs.n, 0.0f, 0.95f, 11);
    const std::vector<glm::vec3> B0 = randomColours(cs.n, 0.0f, 5.0f, 12);
    const std::vector<int> bounces = {1, 3, kInfiniteBounces};
    const std::vector<DenseRGB> T = transportMatrices(F, albedo, bounces, 2);
    for (size_t m = 0; m < bounces.size(); ++m) {
      const std::vector<glm::dvec3> ref = referenceIndirect(F, albedo, B0, bounces[m]);
      EXPECT_LT(maxRelative(multiply(T[m], B0), ref), 1e-4)
          << "n = " << cs.n << ", density " << cs.density << ", " << bouncesLabel(bounces[m]);
    }
  }
}

TEST(Transport, LargerThanOneColumnChunk) {
  // 2100 patches: the sparse product cuts F into column chunks of 2048.
  const uint32_t n = 2100;
  const SparseMatrix F = randomF(n, 0.01, 5);
  const std::vector<glm::vec3> albedo = randomColours(n, 0.2f, 0.9f, 1), B0 = randomColours(n, 0.0f, 1.0f, 2);
  const std::vector<DenseRGB> T = transportMatrices(F, albedo, {4}, 2);
  EXPECT_LT(maxRelative(multiply(T[0], B0), referenceIndirect(F, albedo, B0, 4)), 1e-4);
}

TEST(Transport, HighAlbedoInfiniteAgainstReference) {
  // albedo 0.999 everywhere, open rows (sums 0.95..1): the fp32 LU against the double solve.
  const SparseMatrix F = randomF(400, 0.05, 9, 0.95, 1.0);
  const std::vector<glm::vec3> albedo(F.rows, glm::vec3(0.999f)), B0 = randomColours(F.rows, 0.0f, 1.0f, 4);
  const std::vector<DenseRGB> T = transportMatrices(F, albedo, {kInfiniteBounces}, 2);
  EXPECT_LT(maxRelative(multiply(T[0], B0), referenceIndirect(F, albedo, B0, kInfiniteBounces)), 1e-3);
}

TEST(Transport, ZeroAlbedoGivesFExactly) {
  const SparseMatrix F = randomF(70, 0.3, 2);
  const std::vector<glm::vec3> albedo(F.rows, glm::vec3(0.0f));
  const std::vector<DenseRGB> T = transportMatrices(F, albedo, {1, 5, kInfiniteBounces}, 2);
  for (const DenseRGB& m : T) {
    ASSERT_EQ(m.n, F.rows);
    for (int c = 0; c < 3; ++c) {
      std::vector<float> dense(size_t(F.rows) * F.rows, 0.0f);
      for (uint32_t i = 0; i < F.rows; ++i)
        for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k)
          dense[size_t(i) * F.rows + F.column[k]] = F.value[k];
      EXPECT_EQ(m.channel[c], dense) << "channel " << c;
    }
  }
  const std::vector<glm::vec3> B0 = randomColours(F.rows, 0.0f, 1.0f, 3);
  EXPECT_LT(maxRelative(referenceIndirect(F, albedo, B0, kInfiniteBounces),
                        referenceIndirect(F, albedo, B0, 1)), 1e-15);
}

TEST(Transport, EmptyRowsStayZeroAndFinite) {
  const std::vector<uint32_t> empty = {0, 5, 6, 99};
  const SparseMatrix F = randomF(100, 0.2, 4, 0.8, 1.0, empty);
  const std::vector<glm::vec3> albedo = randomColours(F.rows, 0.3f, 0.9f, 5);
  const std::vector<glm::vec3> B0 = randomColours(F.rows, 0.0f, 1.0f, 6);
  const std::vector<int> bounces = {1, 2, kInfiniteBounces};
  const std::vector<DenseRGB> T = transportMatrices(F, albedo, bounces, 2);
  for (size_t m = 0; m < T.size(); ++m) {
    for (int c = 0; c < 3; ++c) {
      for (float v : T[m].channel[c]) ASSERT_TRUE(std::isfinite(v) && v >= 0);
      for (uint32_t r : empty)
        for (uint32_t j = 0; j < F.rows; ++j) {
          ASSERT_EQ(T[m].at(c, r, j), 0.0f);
          ASSERT_EQ(T[m].at(c, j, r), 0.0f);
        }
    }
    std::vector<glm::dvec3> ref = referenceIndirect(F, albedo, B0, bounces[m]);
    for (uint32_t r : empty) EXPECT_EQ(ref[r], glm::dvec3(0.0));
    std::vector<glm::dvec3> y = multiply(T[m], B0);
    for (uint32_t r : empty) y[r] = ref[r] = glm::dvec3(1.0);  // 0 / 0 otherwise
    EXPECT_LT(maxRelative(y, ref), 1e-4) << bouncesLabel(bounces[m]);
  }
}

TEST(Transport, ClosedSceneWithAlbedoOneIsSingular) {
  const SparseMatrix F = randomF(120, 0.2, 8, 1.0, 1.0);
  const std::vector<glm::vec3> albedo(F.rows, glm::vec3(0.5f, 1.0f, 0.5f));
  try {
    transportMatrices(F, albedo, {kInfiniteBounces}, 2);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("singular"), std::string::npos) << message;
    EXPECT_NE(message.find("green"), std::string::npos) << message;
    EXPECT_NE(message.find("finite number of bounces"), std::string::npos) << message;
  }
  const std::vector<glm::vec3> B0(F.rows, glm::vec3(1.0f));
  try {
    referenceIndirect(F, albedo, B0, kInfiniteBounces);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("spectral radius"), std::string::npos) << message;
    EXPECT_NE(message.find("green"), std::string::npos) << message;
  }
  // Finite bounces are fine: K + 1 times the emission with albedo 1.
  const std::vector<DenseRGB> T = transportMatrices(F, albedo, {4}, 2);
  const std::vector<glm::dvec3> H = multiply(T[0], B0);
  EXPECT_NEAR(1.0 + H[3].y, 5.0, 1e-4);
  EXPECT_NEAR(1.0 + referenceIndirect(F, albedo, B0, 4)[3].y, 5.0, 1e-5);
}

TEST(Transport, GrowingBouncesAreRejected) {
  // Rows summing to 1.5 with albedo 1: the series diverges although I - X is invertible.
  SparseMatrix F = randomF(80, 0.3, 10, 1.5, 1.5);
  const std::vector<glm::vec3> albedo(F.rows, glm::vec3(1.0f)), B0(F.rows, glm::vec3(1.0f));
  EXPECT_THROW(transportMatrices(F, albedo, {kInfiniteBounces}, 2), Error);
  EXPECT_THROW(referenceIndirect(F, albedo, B0, kInfiniteBounces), Error);
}

TEST(Transport, BadArgumentsThrow) {
  const SparseMatrix good = randomF(10, 0.3, 1);
  const std::vector<glm::vec3> albedo(10, glm::vec3(0.5f)), B0(10, glm::vec3(1.0f));
  auto expectError = [&](const SparseMatrix& F, const std::vector<glm::vec3>& a, std::vector<int> bounces,
                         const char* needle) {
    try {
      transportMatrices(F, a, bounces, 1);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  SparseMatrix F = good;
  F.cols = 11;
  expectError(F, albedo, {1}, "square");
  F = good;
  F.rowStart.pop_back();
  expectError(F, albedo, {1}, "row starts");
  F = good;
  F.column[2] = 10;
  expectError(F, albedo, {1}, "columns");
  F = good;
  std::swap(F.column[0], F.column[1]);
  expectError(F, albedo, {1}, "ascending");
  F = good;
  F.value[3] = -0.1f;
  expectError(F, albedo, {1}, ">= 0");
  F.value[3] = NAN;
  expectError(F, albedo, {1}, "finite");
  expectError(good, std::vector<glm::vec3>(9, glm::vec3(0.5f)), {1}, "9 albedos");
  std::vector<glm::vec3> bad = albedo;
  bad[4].g = 1.01f;
  expectError(good, bad, {1}, "albedo of patch 4");
  bad[4].g = NAN;
  expectError(good, bad, {1}, "albedo of patch 4");
  expectError(good, albedo, {0}, "bounces = 0");
  expectError(good, albedo, {3, 17}, "bounces = 17");
  expectError(good, albedo, {-2}, "bounces = -2");
  expectError(good, albedo, {}, "no bounce");

  EXPECT_THROW(referenceIndirect(good, albedo, std::vector<glm::vec3>(11), 1), Error);
  std::vector<glm::vec3> badB0 = B0;
  badB0[2].x = INFINITY;
  EXPECT_THROW(referenceIndirect(good, albedo, badB0, 1), Error);
  EXPECT_THROW(referenceIndirect(good, albedo, B0, 0), Error);
  EXPECT_THROW(referenceIndirect(good, albedo, B0, kInfiniteBounces, 0.0), Error);
  EXPECT_THROW(referenceIndirect(good, albedo, B0, kInfiniteBounces, 1e-12, 0), Error);
  EXPECT_THROW(referenceIndirect(good, bad, B0, 1), Error);
  // Too few iterations to converge.
  EXPECT_THROW(referenceIndirect(good, albedo, B0, kInfiniteBounces, 1e-13, 2), Error);

  const DenseRGB T = transportMatrices(good, albedo, {1}, 1)[0];
  EXPECT_THROW(multiply(T, std::vector<glm::vec3>(9)), Error);
  DenseRGB broken = T;
  broken.channel[1].pop_back();
  EXPECT_THROW(multiply(broken, B0), Error);
}

TEST(Transport, RepeatedAndUnorderedBounceCounts) {
  const SparseMatrix F = randomF(90, 0.2, 12);
  const std::vector<glm::vec3> albedo = randomColours(F.rows, 0.2f, 0.9f, 13);
  const std::vector<int> bounces = {3, 1, kInfiniteBounces, 3};
  const std::vector<DenseRGB> all = transportMatrices(F, albedo, bounces, 2);
  ASSERT_EQ(all.size(), 4u);
  for (size_t m = 0; m < bounces.size(); ++m) {
    const DenseRGB one = transportMatrices(F, albedo, {bounces[m]}, 1)[0];
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(all[m].channel[c].size(), one.channel[c].size());
      for (size_t k = 0; k < one.channel[c].size(); ++k)
        ASSERT_NEAR(all[m].channel[c][k], one.channel[c][k], 1e-6f * (1 + one.channel[c][k]))
            << bouncesLabel(bounces[m]);
    }
  }
  EXPECT_EQ(bouncesName(kInfiniteBounces), "inf");
  EXPECT_EQ(bouncesName(8), "8");
  EXPECT_EQ(transportMatrices(SparseMatrix{0, 0, {0}, {}, {}}, {}, {2, kInfiniteBounces})[1].n, 0u);
}

TEST(Transport, ReportsProgressAndStopsWhenCancelled) {
  const SparseMatrix F = randomF(200, 0.1, 14);
  const std::vector<glm::vec3> albedo = randomColours(F.rows, 0.2f, 0.9f, 15);
  std::vector<double> fractions;
  Progress progress;
  progress.report = [&](const std::string& stage, double f) {
    EXPECT_EQ(stage, "transport");
    fractions.push_back(f);
  };
  TransportStats stats;
  transportMatrices(F, albedo, {5, kInfiniteBounces}, 2, progress, &stats);
  ASSERT_GE(fractions.size(), 10u);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_EQ(fractions.front(), 0.0);
  EXPECT_EQ(fractions.back(), 1.0);
  EXPECT_GT(stats.seconds, 0.0);

  std::atomic<bool> cancel{false};
  Progress cancelling;
  cancelling.cancel = &cancel;
  cancelling.report = [&](const std::string&, double f) {
    if (f > 0.2) cancel = true;
  };
  EXPECT_THROW(transportMatrices(F, albedo, {8}, 2, cancelling), Cancelled);
}

TEST(Reference, InfiniteBouncesConvergeQuicklyAtHighAlbedo) {
  // albedo 0.999 in a closed scene of 1500 patches: the plain fixed-point iteration would
  // need ~30 000 sweeps; the reference must converge to 1e-13 in well under 2 s.
  const SparseMatrix F = randomF(1500, 0.05, 16, 1.0, 1.0);
  const std::vector<glm::vec3> albedo(F.rows, glm::vec3(0.999f));
  const std::vector<glm::vec3> B0 = randomColours(F.rows, 0.0f, 1.0f, 17);
  ReferenceStats stats;
  const auto start = std::chrono::steady_clock::now();
  const std::vector<glm::dvec3> H =
      referenceIndirect(F, albedo, B0, kInfiniteBounces, 1e-13, 1000000, &stats);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 2.0);
  EXPECT_LT(stats.lastChange, 1e-13);
  EXPECT_GT(stats.iterations, 1);
  EXPECT_LT(stats.iterations, 2000);
  // The solution satisfies B = B0 + X B with B = B0 + rho H, i.e. H = F (B0 + rho H).
  std::vector<double> B(F.rows);
  for (int c = 0; c < 3; ++c) {
    for (uint32_t i = 0; i < F.rows; ++i) B[i] = B0[i][c] + albedo[i][c] * H[i][c];
    double worst = 0;
    for (uint32_t i = 0; i < F.rows; ++i) {
      double s = 0;
      for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) s += F.value[k] * B[F.column[k]];
      worst = std::max(worst, std::abs(s - H[i][c]) / H[i][c]);
    }
    EXPECT_LT(worst, 1e-10) << "channel " << c;
  }
  std::printf("reference, 1500 patches, albedo 0.999: %d products, %.3f s\n", stats.iterations, seconds);
}

// Timings for the report (not run by default): --gtest_also_run_disabled_tests.
TEST(Transport, DISABLED_Timings) {
  for (uint32_t n : {2048u, 4096u}) {
    const SparseMatrix F = randomF(n, 0.1, 1);
    const std::vector<glm::vec3> albedo = randomColours(n, 0.2f, 0.9f, 2);
    for (int K : {3, 8, kInfiniteBounces}) {
      TransportStats stats;
      transportMatrices(F, albedo, {K}, 2, {}, &stats);
      std::printf("transport n = %u, %.1f non-zeros per row, K = %s: %.2f s\n", n,
                  double(F.nonZeros()) / n, bouncesName(K).c_str(), stats.seconds);
    }
  }
}
