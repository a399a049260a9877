#pragma once
// Alias tables (Vose 1991) for temporal radiosity (docs/radiosity.md, temporal radiosity):
// each frame the GI samples a few entries of every row of the multi-bounce matrix
// T instead of gathering all of them, with probability proportional to the entry.
//
// Which rows. bounce samples the rows of the block-compressed T (compression.h) itself, in two
// levels, rather than alias tables over the dense rows of T (8 bytes per entry: about 7x the
// compressed matrix) or over the sparse form-factor rows F with the bounces fed back across
// frames (bounce k would arrive k frames after a light change: lag for high albedo):
//   1. per row i, a Vose table over the stored blocks of its block row, weighted by W_ib =
//      sum of w_ij over the row's B entries in block b (threshold + alias: 8 bytes per row and
//      block, 0.48x the block16 matrix's block data, 0.84x block8's), and the row weight
//      R_i = sum_j w_ij;
//   2. inside the chosen block, column j with probability w_ij / W_ib, from the row's B codes
//      (one 16-byte load for block16) and the block's map: cheap enough that a sample costs
//      a few entries of the full gather.
// The weight is the entry's size without its colour factors:
//   w_ij = L(|scale|) t^2 + L(|offset|) t,  t = q_ij / 255,  L(v) = 0.2126 v_r + 0.7152 v_g + 0.0722 v_b
// (the row factor is the same for the whole row; the column factors are near 1 in luminance -
// 0.93..1.12 in the Cornell Box - and multiply B0 once per frame instead, as in the gather). It
// is positive wherever the entry is non-zero (q > 0), so p(j) = w_ij / R_i is a valid proposal
// and one sample R_i T_ij,c / w_ij x_j,c is an unbiased estimate of (T x)_i,c per channel (T_ij
// decoded exactly, colour included); the closer w follows |T|, the lower the variance. Rows
// with R_i = 0 are exactly zero rows of T. All indices are 32-bit (any patch count).
//
// Sampling a table of k outcomes with two 32-bit random numbers r1, r2:
//   s = floor(r1 k / 2^32); keep s if r2 < threshold[s], else take alias[s].
// A threshold of 0xffffffff always comes with alias[s] = s (the outcome is kept for sure).
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/compression.h"
#include "engine/bake/progress.h"

namespace bounce::bake {

struct AliasEntry {
  uint32_t threshold = 0;  // keep probability * 2^32 (0xffffffff: always, with alias = self)
  uint32_t alias = 0;      // outcome taken otherwise (an index into the same table)
  bool operator==(const AliasEntry&) const = default;
};

// Vose's construction over k = weights.size() outcomes (done in double precision). Throws
// bounce::Error naming `what` for no outcomes, more than 2^32 - 1, or a negative, NaN or
// infinite weight. All weights zero gives a table that is never meant to be sampled (callers
// keep the row sum and skip it): every outcome keeps itself.
std::vector<AliasEntry> buildAliasTable(const std::vector<double>& weights, const std::string& what = "alias table");
void buildAliasTable(const double* weights, uint32_t k, AliasEntry* out, const std::string& what = "alias table");
// The probability of each outcome a table encodes (what sampleAlias() returns, exactly up to
// the 2^-32 granularity of r1 and r2).
std::vector<double> aliasProbabilities(const AliasEntry* table, uint32_t k);
inline uint32_t sampleAlias(const AliasEntry* table, uint32_t k, uint32_t r1, uint32_t r2) {
  const uint32_t s = uint32_t((uint64_t(r1) * k) >> 32);
  return r2 < table[s].threshold ? s : table[s].alias;
}

// The two-level tables of a compressed matrix (see above). Rows of block row r (rows
// rB .. rB + B - 1, fewer in the last one) each have K_r = blockRowStart[r+1] - blockRowStart[r]
// entries, the local index of a block in its block row; row i's table starts at
//   tableStart(i) = B * blockRowStart[r] + (i - rB) * K_r,   r = i / B
// so a shader finds it without an index array.
struct RowAliasTables {
  uint32_t n = 0, blockSize = 0;
  std::vector<float> rowWeight;      // R_i per row (0: zero row)
  std::vector<AliasEntry> entries;   // tables of all rows, in row order

  uint64_t bytes() const { return 4 * uint64_t(rowWeight.size()) + 8 * uint64_t(entries.size()); }
  bool empty() const { return n == 0; }
};
uint64_t aliasTableStart(const CompressedMatrix& m, uint32_t row);
uint64_t aliasTableEntries(const CompressedMatrix& m);  // what `entries` must hold

// Builds the tables from the decoded matrix (multi-threaded: jobs threads, 0: all cores; the
// result does not depend on the thread count). Reports progress as stage "alias tables" and
// honours cancellation. Throws bounce::Error for an inconsistent matrix.
RowAliasTables buildRowAliasTables(const CompressedMatrix& m, unsigned jobs = 0, const Progress& progress = {});
// The problem with tables for this matrix ("" if none): sizes, aliases in range, thresholds
// of 0xffffffff only with alias = self, finite non-negative row weights.
std::string checkRowAliasTables(const RowAliasTables& t, const CompressedMatrix& m);

// Row `row` of stored block `block` (a block of the row's block row): the sampling weights w of
// its B columns (0 past the last patch), in single precision with exactly the operations and
// order of shaders/gi_temporal.comp, so that the CPU reference estimator (temporal.h) makes the
// same choices as the GPU.
void rowSliceWeights(const CompressedMatrix& m, uint64_t block, uint32_t row, float* weight);
// Entry `e` (0..B-1) of that row slice decoded without its column colour factor (rgb), like the
// shader: T_ij,c = this_c * columnColour_j,c.
glm::vec3 decodeEntryWithoutColumn(const CompressedMatrix& m, uint64_t block, uint32_t row, uint32_t e);

}  // namespace bounce::bake
