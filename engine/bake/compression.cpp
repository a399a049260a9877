#include "engine/bake/compression.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "engine/bake/block_encoder.h"
#include "engine/bake/matrix_checks.h"
#include "engine/error.h"

namespace bounce::bake {

using detail::checkBlockSize;
using detail::checkDense;

std::string compressionName(Compression c) {
  switch (c) {
    case Compression::None: return "none";
    case Compression::Block8: return "block8";
    case Compression::Block16: return "block16";
  }
  return "none";
}

Compression parseCompression(const std::string& s) {
  for (Compression c : {Compression::None, Compression::Block8, Compression::Block16})
    if (s == compressionName(c)) return c;
  throw Error("compression '" + s + "': expected none, block8 or block16");
}

std::string firstBounceName(FirstBounce f) {
  switch (f) {
    case FirstBounce::Auto: return "auto";
    case FirstBounce::Separate: return "separate";
    case FirstBounce::InMatrix: return "in-matrix";
  }
  return "auto";
}

FirstBounce parseFirstBounce(const std::string& s) {
  for (FirstBounce f : {FirstBounce::Auto, FirstBounce::Separate, FirstBounce::InMatrix})
    if (s == firstBounceName(f)) return f;
  throw Error("first bounce '" + s + "': expected auto, separate or in-matrix");
}

void checkDropBudget(double budget, const char* what) {
  if (!validDropBudget(budget))
    throw Error(std::string(what) + ": drop budget " + std::to_string(budget) + ", expected 0 to " +
                std::to_string(kMaxDropBudget) + " (the share of a receiver's light its dropped blocks may carry)");
}

namespace {

// globalScale = largest entry / kScaleTop: the largest block's scales sit near kScaleTop,
// with room above for least-squares scales that exceed the block maximum (colour channels
// above the mean), and blocks down to 2^-14 / kScaleTop = 6e-8 of the largest entry keep full
// half precision (smaller ones are negligible and stored as zero, so no half subnormals reach
// the GPU).
constexpr float kScaleTop = 1024.0f;

// --- Stage 1: the entries' range and each row's light ------------------------------------------

struct EntryScan {
  std::vector<double> rowMagnitude;  // per row: the sum of its channel means (its light for a uniform input)
  float largest = 0, smallest = 0;
  bool finite = true;
};

EntryScan scanEntries(const DenseRGB& m, tbb::task_arena& arena) {
  const uint32_t n = m.n;
  EntryScan scan;
  scan.rowMagnitude.resize(n);
  arena.execute([&] {
    struct Extremes {
      float largest = 0, smallest = 0;
      bool finite = true;
    };
    std::vector<Extremes> rowExtremes(n);
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n, 64), [&](const tbb::blocked_range<uint32_t>& r) {
      for (uint32_t i = r.begin(); i < r.end(); ++i) {
        Extremes e;
        double sum = 0;
        for (int c = 0; c < 3; ++c)
          for (uint32_t j = 0; j < n; ++j) {
            const float v = m.channel[c][size_t(i) * n + j];
            e.finite = e.finite && std::isfinite(v);
            e.largest = std::max(e.largest, v);
            e.smallest = std::min(e.smallest, v);
            sum += std::max(v, 0.0f);
          }
        scan.rowMagnitude[i] = sum / 3;
        rowExtremes[i] = e;
      }
    });
    for (const Extremes& e : rowExtremes) {
      scan.largest = std::max(scan.largest, e.largest);
      scan.smallest = std::min(scan.smallest, e.smallest);
      scan.finite = scan.finite && e.finite;
    }
  });
  return scan;
}

void checkEntries(const EntryScan& scan) {
  if (!scan.finite) throw Error("compress: the matrix has non-finite entries");
  // Entries are >= 0 (a sum of non-negative light paths); rounding can leave tiny negatives,
  // which become zero. Anything larger is not a transport matrix.
  if (scan.smallest < -1e-5f * scan.largest)
    throw Error("compress: the matrix has an entry " + std::to_string(scan.smallest) + " < 0 (largest " +
                std::to_string(scan.largest) + ")");
}

double meanOf(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return values.empty() ? 0 : sum / double(values.size());
}

// --- Stage 2: the row and column colour factors -------------------------------------------------

struct ColourFactors {
  std::vector<glm::dvec3> row, column;
};

// Alternately, each row's and each column's channel sums over its channel-mean sum (of the
// matrix with the other side's factors divided out), twice.
ColourFactors fitColourFactors(const DenseRGB& m, tbb::task_arena& arena) {
  const uint32_t n = m.n;
  ColourFactors f{std::vector<glm::dvec3>(n, glm::dvec3(1)), std::vector<glm::dvec3>(n, glm::dvec3(1))};
  std::vector<glm::dvec3>&rowF = f.row, &colF = f.column;
  auto ratio = [](glm::dvec3 sum, double mean) {
    glm::dvec3 r = mean > 0 ? sum / mean : glm::dvec3(1);
    for (int c = 0; c < 3; ++c)
      if (!(r[c] > 1e-3)) r[c] = 1e-3;  // a channel without light: any small positive factor
    return r;
  };
  arena.execute([&] {
    for (int round = 0; round < 2; ++round) {
      tbb::parallel_for(tbb::blocked_range<uint32_t>(0, n, 16), [&](const tbb::blocked_range<uint32_t>& r) {
        for (uint32_t i = r.begin(); i < r.end(); ++i) {
          glm::dvec3 sum(0);
          for (int c = 0; c < 3; ++c) {
            const float* row = &m.channel[c][size_t(i) * n];
            for (uint32_t j = 0; j < n; ++j) sum[c] += std::max(row[j], 0.0f) / colF[j][c];
          }
          rowF[i] = ratio(sum, (sum.x + sum.y + sum.z) / 3);
        }
      });
      // Column sums row by row (cache friendly), in a fixed number of row chunks whose partial
      // sums are added in chunk order: the same result whatever the thread count.
      const uint32_t chunks = std::min<uint32_t>(n, 32);
      std::vector<std::vector<glm::dvec3>> partial(chunks, std::vector<glm::dvec3>(n, glm::dvec3(0)));
      tbb::parallel_for(uint32_t(0), chunks, [&](uint32_t k) {
        std::vector<glm::dvec3>& sum = partial[k];
        for (uint32_t i = uint32_t(uint64_t(n) * k / chunks); i < uint32_t(uint64_t(n) * (k + 1) / chunks); ++i)
          for (int c = 0; c < 3; ++c) {
            const float* row = &m.channel[c][size_t(i) * n];
            const double inv = 1.0 / rowF[i][c];
            for (uint32_t j = 0; j < n; ++j) sum[j][c] += std::max(row[j], 0.0f) * inv;
          }
      });
      std::vector<glm::dvec3> colSum(n, glm::dvec3(0));
      for (const std::vector<glm::dvec3>& p : partial)
        for (uint32_t j = 0; j < n; ++j) colSum[j] += p[j];
      for (uint32_t j = 0; j < n; ++j) colF[j] = ratio(colSum[j], (colSum[j].x + colSum[j].y + colSum[j].z) / 3);
    }
  });
  return f;
}

void storeColourFactors(const ColourFactors& f, CompressedMatrix& out) {
  const uint32_t n = out.n;
  out.rowColour.assign(size_t(n) * 4, 0.0f);
  out.columnColour.assign(size_t(n) * 4, 0.0f);
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      out.rowColour[size_t(i) * 4 + c] = float(f.row[i][c]);
      out.columnColour[size_t(i) * 4 + c] = float(f.column[i][c]);
    }
}

// --- Stage 3: the global scale ------------------------------------------------------------------

// From the largest entry with the factors divided out (what the blocks encode), at least scaleFloor.
float globalScaleFor(const DenseRGB& m, const CompressedMatrix& out, float scaleFloor) {
  const uint32_t n = m.n;
  float largestNormalised = 0;
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j)
      for (int c = 0; c < 3; ++c)
        largestNormalised = std::max(
            largestNormalised, float(std::max(m.channel[c][size_t(i) * n + j], 0.0f) /
                                     (out.rowColour[size_t(i) * 4 + c] * out.columnColour[size_t(j) * 4 + c])));
  const float largest = std::max(largestNormalised, std::isfinite(scaleFloor) ? scaleFloor : 0.0f);
  return largest > 0 ? largest / kScaleTop : 1.0f;
}

// --- Stage 4: the blocks, block row by block row ------------------------------------------------

// Adds, per row of one encoded block, sum_j columnColour_c(j) g (s_c u_j + o_c t_j): the
// decoded row sum without the row's own colour factor. colour: the block's first column's 4
// floats; columns: the block's columns inside the matrix.
void addDecodedRowSums(const uint32_t* words, uint32_t b, float g, const float* colour, uint32_t columns,
                       glm::dvec3* sum) {
  const BlockMap map = decodeBlockMap(words);
  for (uint32_t i = 0; i < b; ++i) {
    const glm::vec3 chroma = blockRowChroma(words, b, i);
    for (uint32_t j = 0; j < columns; ++j) {
      const double t = blockCode(words, i * b + j) / 255.0;
      for (int c = 0; c < 3; ++c)
        sum[i][c] += double(colour[j * 4 + c]) * g * (map.scale[c] * t * t + map.offset[c] * t) * chroma[c];
    }
  }
}

// The raw (non-negative) entry sums of block row br: segment[(bc * b + i) * 3 + c] over block
// column bc of row i, channel c; rowSum[i] over the whole row.
void blockRowSums(const DenseRGB& m, uint32_t br, uint32_t b, std::vector<double>& segment,
                  std::vector<glm::dvec3>& rowSum) {
  const uint32_t n = m.n, rows = (n + b - 1) / b;
  segment.assign(size_t(rows) * b * 3, 0.0);
  rowSum.assign(b, glm::dvec3(0.0));
  for (uint32_t i = 0; i < b && br * b + i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const float* row = &m.channel[c][size_t(br * b + i) * n];
      for (uint32_t j = 0; j < n; ++j) {
        const double v = std::max(row[j], 0.0f);
        segment[(size_t(j / b) * b + i) * 3 + c] += v;
        rowSum[i][c] += v;
      }
    }
}

// Which block columns of a block row to drop (one flag each): its blocks in increasing order of
// their largest share of a row's light (channel means, a uniform input), each dropped while
// every row of the block row keeps within `budget` of its light dropped in all. segment and
// rowSum from blockRowSums().
void chooseDroppedBlocks(const std::vector<double>& segment, const std::vector<glm::dvec3>& rowSum, uint32_t b,
                         double budget, std::vector<char>& dropped) {
  const uint32_t rows = uint32_t(dropped.size());
  auto share = [&](uint32_t bc, uint32_t i) {
    const double* s = &segment[(size_t(bc) * b + i) * 3];
    const double all = rowSum[i].x + rowSum[i].y + rowSum[i].z;
    return all > 0 ? (s[0] + s[1] + s[2]) / all : 0.0;
  };
  std::vector<std::pair<double, uint32_t>> order;
  for (uint32_t bc = 0; bc < rows; ++bc) {
    double largest = 0;
    for (uint32_t i = 0; i < b; ++i) largest = std::max(largest, share(bc, i));
    if (largest > 0 && largest <= budget) order.emplace_back(largest, bc);
  }
  std::sort(order.begin(), order.end());
  std::vector<double> lost(b, 0.0);
  for (const auto& [largest, bc] : order) {
    bool fits = true;
    for (uint32_t i = 0; i < b && fits; ++i) fits = lost[i] + share(bc, i) <= budget;
    if (!fits) continue;
    for (uint32_t i = 0; i < b; ++i) lost[i] += share(bc, i);
    dropped[bc] = 1;
  }
}


// What the encoding of every block row reads.
struct BlockRowInput {
  const DenseRGB& m;
  const std::vector<double>& rowMagnitude;  // EntryScan's
  double meanMagnitude;
  double dropBudget;
};

// One thread's working memory for encoding block rows.
struct BlockRowScratch {
  BlockRowScratch(uint32_t b, float globalScale, uint32_t words)
      : encoder(b, globalScale), v(3 * b * b), weight(b), blockWords(words) {}
  detail::BlockEncoder encoder;
  std::vector<float> v;         // the block's entries, factors divided out (BlockEncoder::encode)
  std::vector<double> weight;   // per row of the block row
  std::vector<uint32_t> blockWords;
  std::vector<double> segment;  // blockRowSums()
  std::vector<glm::dvec3> rowSum, decodedSum;
  std::vector<char> dropped;
};

// The stored blocks of one block row: their block columns and words.
struct EncodedBlockRow {
  std::vector<uint32_t> columns, words;
};

// The fit's weight of each row of block row br: 1 / its magnitude^2, the magnitude floored at
// 1e-3 of the mean (rows far below it would get all the precision); 0 past the last patch.
void blockRowWeights(const BlockRowInput& in, uint32_t br, uint32_t b, std::vector<double>& weight) {
  const uint32_t n = in.m.n;
  for (uint32_t i = 0; i < b; ++i) {
    const uint32_t row = br * b + i;
    const double magnitude = row < n ? std::max(in.rowMagnitude[row], 1e-3 * in.meanMagnitude) : 0.0;
    weight[i] = magnitude > 0 ? 1.0 / (magnitude * magnitude) : 0.0;
  }
}

// The entries of block (br, bc) with the colour factors divided out into v (3 channels of B*B,
// row-major, zero padded); whether any is > 0.
bool blockEntries(const DenseRGB& m, const CompressedMatrix& out, uint32_t br, uint32_t bc, std::vector<float>& v) {
  const uint32_t n = m.n, b = out.blockSize;
  bool any = false;
  for (int c = 0; c < 3; ++c)
    for (uint32_t i = 0; i < b; ++i)
      for (uint32_t j = 0; j < b; ++j) {
        const uint32_t row = br * b + i, col = bc * b + j;
        const float x = row < n && col < n
                            ? std::max(m.channel[c][size_t(row) * n + col], 0.0f) /
                                  (out.rowColour[size_t(row) * 4 + c] * out.columnColour[size_t(col) * 4 + c])
                            : 0.0f;
        v[(c * b + i) * b + j] = x;
        any = any || x > 0;
      }
  return any;
}

// Each row's colour factor then makes its decoded sum the exact one, per channel: the light of
// dropped blocks goes to the row's kept entries in proportion, and the quantisation's bias per
// row goes too. A uniform input (a furnace) gets its exact result; for any input a row's error
// from dropping is at most dropBudget x its sum x the largest input. Only this block row's rows
// are written (other threads read theirs). The correction stays within 0.8-1.25 on the Cornell
// Box (4.2k patches) and Sponza (5k); one beyond 1/4-4 (a row whose codes decode to almost
// nothing) would amplify the codes' noise, and is not applied.
void matchRowSums(const std::vector<glm::dvec3>& rowSum, const std::vector<glm::dvec3>& decodedSum, uint32_t br,
                  CompressedMatrix& out) {
  const uint32_t b = out.blockSize;
  for (uint32_t i = 0; i < b && br * b + i < out.n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double exact = rowSum[i][c];
      float& factor = out.rowColour[size_t(br * b + i) * 4 + c];
      const double decoded = decodedSum[i][c] * factor;
      if (exact > 0 && decoded > 0 && exact / decoded <= 4 && exact / decoded >= 0.25)
        factor = float(factor * (exact / decoded));
    }
}

// Block row br: its kept blocks encoded into `row`, then its rows' exact sums.
void encodeBlockRow(const BlockRowInput& in, uint32_t br, BlockRowScratch& s, CompressedMatrix& out,
                    EncodedBlockRow& row) {
  const uint32_t n = in.m.n, b = out.blockSize, rows = out.blockRows;
  blockRowSums(in.m, br, b, s.segment, s.rowSum);
  s.dropped.assign(rows, 0);
  if (in.dropBudget > 0) chooseDroppedBlocks(s.segment, s.rowSum, b, in.dropBudget, s.dropped);
  s.decodedSum.assign(b, glm::dvec3(0));
  blockRowWeights(in, br, b, s.weight);
  for (uint32_t bc = 0; bc < rows; ++bc) {
    if (s.dropped[bc]) continue;
    if (!blockEntries(in.m, out, br, bc, s.v) || !s.encoder.encode(s.v.data(), s.weight.data(), s.blockWords.data()))
      continue;
    row.columns.push_back(bc);
    row.words.insert(row.words.end(), s.blockWords.begin(), s.blockWords.end());
    addDecodedRowSums(s.blockWords.data(), b, out.globalScale, &out.columnColour[size_t(bc) * b * 4],
                      std::min(b, n - bc * b), s.decodedSum.data());
  }
  matchRowSums(s.rowSum, s.decodedSum, br, out);
}

std::vector<EncodedBlockRow> encodeBlockRows(const BlockRowInput& in, CompressedMatrix& out, tbb::task_arena& arena) {
  std::vector<EncodedBlockRow> encoded(out.blockRows);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, out.blockRows, 1), [&](const tbb::blocked_range<uint32_t>& r) {
      BlockRowScratch scratch(out.blockSize, out.globalScale, out.wordsPerBlock());
      for (uint32_t br = r.begin(); br < r.end(); ++br) encodeBlockRow(in, br, scratch, out, encoded[br]);
    });
  });
  return encoded;
}

// The block rows' blocks into the matrix's tables, in block row order.
void storeBlockRows(const std::vector<EncodedBlockRow>& encoded, CompressedMatrix& out) {
  out.blockRowStart.assign(1, 0);
  for (const EncodedBlockRow& row : encoded) {
    out.blockColumn.insert(out.blockColumn.end(), row.columns.begin(), row.columns.end());
    out.blockData.insert(out.blockData.end(), row.words.begin(), row.words.end());
    out.blockRowStart.push_back(uint32_t(out.blockColumn.size()));
  }
}

}  // namespace

CompressedMatrix compressMatrix(const DenseRGB& m, uint32_t blockSize, unsigned jobs, double dropBudget,
                                float scaleFloor) {
  checkBlockSize(blockSize, "compress");
  checkDense(m, "compress");
  checkDropBudget(dropBudget, "compress");
  CompressedMatrix out;
  out.n = m.n;
  out.blockSize = blockSize;
  out.blockRows = (m.n + blockSize - 1) / blockSize;
  tbb::task_arena arena{int(detail::threadCount(jobs))};
  const EntryScan scan = scanEntries(m, arena);
  checkEntries(scan);
  storeColourFactors(fitColourFactors(m, arena), out);
  out.globalScale = globalScaleFor(m, out, scaleFloor);
  const BlockRowInput input{m, scan.rowMagnitude, meanOf(scan.rowMagnitude), dropBudget};
  storeBlockRows(encodeBlockRows(input, out, arena), out);
  return out;
}

bool separatesFirstBounce(FirstBounce mode, int bounces, const SparseMatrix& F, const DenseRGB& T, uint32_t blockSize) {
  if (mode != FirstBounce::Auto) return mode == FirstBounce::Separate;
  if (bounces == 1) return false;  // T is F: nothing would be left in the blocks
  checkBlockSize(blockSize, "first bounce");
  checkDense(T, "first bounce");
  const uint32_t n = T.n, rows = (n + blockSize - 1) / blockSize;
  std::vector<char> nonzero(size_t(rows) * rows, 0);
  for (int c = 0; c < 3; ++c)
    for (uint32_t i = 0; i < n; ++i) {
      const float* row = &T.channel[c][size_t(i) * n];
      char* flags = &nonzero[size_t(i / blockSize) * rows];
      for (uint32_t j = 0; j < n; ++j)
        if (row[j] > 0) flags[j / blockSize] = 1;
    }
  uint64_t blocks = 0;
  for (char f : nonzero) blocks += uint64_t(f);
  const double blockBytes = double(blocks) * 4.0 * gpuWordsPerBlock(blockSize);
  return double(F.nonZeros()) * 8.0 <= kFirstBounceShare * blockBytes;
}

CompressedMatrix compressWithoutFirstBounce(DenseRGB& T, const SparseMatrix& F, uint32_t blockSize, unsigned jobs,
                                            double dropBudget) {
  checkDense(T, "first bounce");
  float largest = 0;
  for (const auto& c : T.channel)
    for (float v : c) largest = std::max(largest, v);
  subtractFirstBounce(T, F);
  CompressedMatrix m = compressMatrix(T, blockSize, jobs, dropBudget, largest);
  m.firstBounceSeparate = true;
  return m;
}

void subtractFirstBounce(DenseRGB& T, const SparseMatrix& F) {
  checkDense(T, "first bounce");
  detail::checkFormFactorsFit(F, T.n, "first bounce");
  for (uint32_t i = 0; i < T.n; ++i)
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k)
      for (int c = 0; c < 3; ++c) {
        float& v = T.channel[c][size_t(i) * T.n + F.column[k]];
        v = std::max(0.0f, v - F.value[k]);
      }
}

}  // namespace bounce::bake
