// Alias tables (engine/bake/alias_table.h): Vose tables reproduce their weights exactly, the
// two-level tables of a compressed matrix give p(j) = w_ij / R_i for every entry, zero rows,
// single-entry rows, huge dynamic range, more than 65,535 patches, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/bake/alias_table.h"
#include "engine/bake/temporal.h"
#include "engine/error.h"

using namespace bounce;
using bake::AliasEntry;

namespace {

double worstProbabilityError(const std::vector<double>& w) {
  const std::vector<AliasEntry> t = bake::buildAliasTable(w);
  const std::vector<double> p = bake::aliasProbabilities(t.data(), uint32_t(t.size()));
  double sum = 0;
  for (double x : w) sum += x;
  double worst = 0;
  for (size_t s = 0; s < w.size(); ++s) worst = std::max(worst, std::abs(p[s] - w[s] / sum));
  return worst;
}

// p(j) of the two-level tables for every column of `row`: p(block) from the table times
// w_ij / W_ib inside the block.
std::vector<double> rowProbabilities(const bake::CompressedMatrix& m, const bake::RowAliasTables& t, uint32_t row,
                                     std::vector<double>* weights) {
  std::vector<double> p(m.n, 0.0);
  weights->assign(m.n, 0.0);
  const uint32_t B = m.blockSize, r = row / B, first = m.blockRowStart[r], K = m.blockRowStart[r + 1] - first;
  if (K == 0) return p;
  const std::vector<double> pb = bake::aliasProbabilities(t.entries.data() + bake::aliasTableStart(m, row), K);
  float w[16];
  for (uint32_t k = 0; k < K; ++k) {
    bake::rowSliceWeights(m, first + k, row, w);
    double total = 0;
    for (uint32_t e = 0; e < B; ++e) total += w[e];
    for (uint32_t e = 0; e < B; ++e) {
      const uint32_t col = m.blockColumn[first + k] * B + e;
      if (col >= m.n) continue;
      (*weights)[col] += w[e];
      if (total > 0) p[col] += pb[k] * w[e] / total;
    }
  }
  return p;
}

}  // namespace

TEST(GiAliasTable, VoseProbabilitiesEqualTheWeights) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (uint32_t k : {1u, 2u, 3u, 7u, 64u, 1000u, 4375u}) {
    std::vector<double> w(k);
    for (double& x : w) x = u(rng);
    EXPECT_LT(worstProbabilityError(w), 1e-9) << k << " outcomes";
  }
}

TEST(GiAliasTable, HugeDynamicRangeAndZeroWeights) {
  std::vector<double> w = {1e-30, 1e30, 0, 1, 1e-12, 0, 5e29, 1e-300};
  const std::vector<AliasEntry> t = bake::buildAliasTable(w);
  const std::vector<double> p = bake::aliasProbabilities(t.data(), uint32_t(t.size()));
  double sum = 0;
  for (double x : w) sum += x;
  for (size_t s = 0; s < w.size(); ++s) EXPECT_NEAR(p[s], w[s] / sum, 1e-9) << s;
  // Zero weights are never the outcome: always passed on to their alias.
  EXPECT_EQ(t[2].threshold, 0u);
  EXPECT_EQ(t[5].threshold, 0u);
  EXPECT_NE(t[2].alias, 2u);
  // Exhaustive check of the sampling rule on a coarse grid of r1 and r2 for that table.
  std::vector<double> hits(w.size(), 0);
  const int steps = 2000;
  for (int a = 0; a < steps; ++a)
    for (int b = 0; b < steps; ++b) {
      const uint32_t r1 = uint32_t((a + 0.5) / steps * 4294967296.0), r2 = uint32_t((b + 0.5) / steps * 4294967296.0);
      hits[bake::sampleAlias(t.data(), uint32_t(t.size()), r1, r2)] += 1.0 / (double(steps) * steps);
    }
  EXPECT_EQ(hits[2], 0.0);
  EXPECT_EQ(hits[5], 0.0);
  EXPECT_NEAR(hits[1], 1e30 / sum, 1e-3);
  EXPECT_NEAR(hits[6], 5e29 / sum, 1e-3);
}

TEST(GiAliasTable, SingleOutcomeAndAllZero) {
  const std::vector<AliasEntry> one = bake::buildAliasTable({3.5});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].threshold, 0xffffffffu);
  EXPECT_EQ(one[0].alias, 0u);
  EXPECT_EQ(bake::sampleAlias(one.data(), 1, 0xffffffffu, 0xffffffffu), 0u);
  const std::vector<AliasEntry> zeros = bake::buildAliasTable({0, 0, 0});
  for (uint32_t s = 0; s < 3; ++s) EXPECT_EQ(zeros[s].alias, s);
}

TEST(GiAliasTable, BadInputIsAnError) {
  EXPECT_THROW(bake::buildAliasTable(std::vector<double>{}), Error);
  EXPECT_THROW(bake::buildAliasTable({1, -1}), Error);
  EXPECT_THROW(bake::buildAliasTable({1, std::nan("")}), Error);
  EXPECT_THROW(bake::buildAliasTable({1, INFINITY}), Error);
  EXPECT_THROW(bake::buildAliasTable({1e308, 1e308}), Error);  // the sum overflows
  try {
    bake::buildAliasTable({1, -2}, "row 17");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("row 17"), std::string::npos) << e.what();
  }
  bake::CompressedMatrix m = bake::syntheticBlockMatrix(100, 16, 1, 3);
  m.blockColumn[2] = 1000;
  EXPECT_THROW(bake::buildRowAliasTables(m), Error);
  bake::CompressedMatrix bad = bake::syntheticBlockMatrix(100, 16, 1, 3);
  bad.blockRowStart.pop_back();
  EXPECT_THROW(bake::buildRowAliasTables(bad), Error);
}

// Every entry of every row: p(j) from the two levels equals w_ij / R_i, the row weight is the
// sum of w_ij, and zero rows (all-zero codes, or a block row without blocks) have R_i = 0.
TEST(GiAliasTable, TwoLevelTablesSampleEachEntryByItsWeight) {
  for (uint32_t B : {8u, 16u}) {
    const std::vector<uint32_t> zeroRows = {5, 77, 130};
    const bake::CompressedMatrix m = bake::syntheticBlockMatrix(300, B, 2, 11, zeroRows, 3);
    const bake::RowAliasTables t = bake::buildRowAliasTables(m, 2);
    ASSERT_EQ(bake::checkRowAliasTables(t, m), "");
    double worst = 0;
    for (uint32_t i = 0; i < m.n; ++i) {
      std::vector<double> w;
      const std::vector<double> p = rowProbabilities(m, t, i, &w);
      double R = 0;
      for (double x : w) R += x;
      const bool zero = std::find(zeroRows.begin(), zeroRows.end(), i) != zeroRows.end() || i / B == 3;
      if (zero) {
        EXPECT_EQ(t.rowWeight[i], 0.0f) << "row " << i;
        continue;
      }
      ASSERT_GT(R, 0) << "row " << i;
      EXPECT_NEAR(t.rowWeight[i], R, 1e-6 * R) << "row " << i;
      for (uint32_t j = 0; j < m.n; ++j) worst = std::max(worst, std::abs(p[j] - w[j] / R));
    }
    EXPECT_LT(worst, 1e-6) << "block size " << B;
  }
}

// More than 65,535 patches: 70,000 rows, banded blocks; indices past 16 bits are reached.
TEST(GiAliasTable, SeventyThousandPatches) {
  const bake::CompressedMatrix m = bake::syntheticBlockMatrix(70000, 16, 1, 5);
  const bake::RowAliasTables t = bake::buildRowAliasTables(m, 2);
  ASSERT_EQ(bake::checkRowAliasTables(t, m), "");
  EXPECT_EQ(t.entries.size(), bake::aliasTableEntries(m));
  EXPECT_GT(bake::aliasTableStart(m, 69999), 65535u * 2);
  // Table bytes against the matrix's: 8 per (row, block) against 268 per block of 256 entries.
  std::printf("70k patches: %zu blocks, matrix %.1f MB, alias tables %.1f MB (%.2fx)\n", size_t(m.blockCount()),
              m.bytes() / 1e6, t.bytes() / 1e6, double(t.bytes()) / double(m.bytes()));
  EXPECT_LT(t.bytes(), m.bytes());
  for (uint32_t i : {0u, 65535u, 65536u, 69999u}) {
    std::vector<double> w;
    const std::vector<double> p = rowProbabilities(m, t, i, &w);
    double R = 0, worst = 0;
    for (double x : w) R += x;
    for (uint32_t j = 0; j < m.n; ++j) worst = std::max(worst, std::abs(p[j] - w[j] / R));
    EXPECT_LT(worst, 1e-6) << "row " << i;
  }
  // Sampling row 69999 reaches columns above 65,535 only: its band is the last block columns.
  const uint32_t row = 69999, r = row / 16, first = m.blockRowStart[r], K = m.blockRowStart[r + 1] - first;
  for (uint32_t s = 0; s < 100; ++s) {
    const uint32_t slot = bake::sampleAlias(t.entries.data() + bake::aliasTableStart(m, row), K,
                                            bake::temporalRandom(1, row, 0, 2 * s),
                                            bake::temporalRandom(1, row, 0, 2 * s + 1));
    ASSERT_LT(slot, K);
    EXPECT_GT(m.blockColumn[first + slot] * 16, 65535u);
  }
}

TEST(GiAliasTable, TablesDoNotDependOnThreads) {
  const bake::CompressedMatrix m = bake::syntheticBlockMatrix(1000, 16, 3, 9);
  const bake::RowAliasTables a = bake::buildRowAliasTables(m, 1), b = bake::buildRowAliasTables(m, 2);
  EXPECT_EQ(a.entries, b.entries);
  EXPECT_EQ(a.rowWeight, b.rowWeight);
}

TEST(GiAliasTable, CheckFindsBrokenTables) {
  const bake::CompressedMatrix m = bake::syntheticBlockMatrix(200, 16, 1, 2);
  const bake::RowAliasTables good = bake::buildRowAliasTables(m);
  bake::RowAliasTables t = good;
  t.entries[10].alias = 99;
  EXPECT_NE(bake::checkRowAliasTables(t, m), "");
  t = good;
  t.entries.pop_back();
  EXPECT_NE(bake::checkRowAliasTables(t, m), "");
  t = good;
  t.rowWeight[3] = -1;
  EXPECT_NE(bake::checkRowAliasTables(t, m), "");
  t = good;
  t.rowWeight[3] = NAN;
  EXPECT_NE(bake::checkRowAliasTables(t, m), "");
  t = good;
  t.n = 199;
  EXPECT_NE(bake::checkRowAliasTables(t, m), "");
}
