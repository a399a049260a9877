#include "engine/bake/alias_table.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "engine/error.h"

namespace bounce::bake {
namespace {

constexpr double kTwo32 = 4294967296.0;

uint32_t toThreshold(double keep) {
  const double t = std::round(keep * kTwo32);
  return t >= kTwo32 - 1 ? 0xffffffffu : t <= 0 ? 0u : uint32_t(t);
}

void checkMatrix(const CompressedMatrix& m) {
  if (m.n == 0) throw Error("alias tables: compressed matrix without patches");
  if (std::string problem = validate(m); !problem.empty()) throw Error("alias tables: compressed matrix: " + problem);
}

}  // namespace

void buildAliasTable(const double* weights, uint32_t k, AliasEntry* out, const std::string& what) {
  if (k == 0) throw Error(what + ": no outcomes");
  if (k == 0xffffffffu) throw Error(what + ": too many outcomes");
  double sum = 0;
  for (uint32_t s = 0; s < k; ++s) {
    if (!std::isfinite(weights[s]) || weights[s] < 0)
      throw Error(what + ": weight " + std::to_string(s) + " is " + std::to_string(weights[s]));
    sum += weights[s];
  }
  if (!std::isfinite(sum)) throw Error(what + ": the weights' sum overflows");
  for (uint32_t s = 0; s < k; ++s) out[s] = {0xffffffffu, s};
  if (sum == 0) return;
  // Vose: scaled probabilities q = p k; pair each small one (q < 1) with a large one, which
  // gives it 1 - q of its mass. Work lists as index stacks, so the result is deterministic.
  std::vector<double> q(k);
  std::vector<uint32_t> small, large;
  for (uint32_t s = 0; s < k; ++s) {
    q[s] = weights[s] / sum * double(k);
    (q[s] < 1.0 ? small : large).push_back(s);
  }
  while (!small.empty() && !large.empty()) {
    const uint32_t l = small.back(), g = large.back();
    small.pop_back();
    out[l] = {toThreshold(q[l]), g};
    if (out[l].threshold == 0xffffffffu) out[l].alias = l;  // q rounds to 1: keep for sure
    q[g] = (q[g] + q[l]) - 1.0;
    if (q[g] < 1.0) {
      large.pop_back();
      small.push_back(g);
    }
  }
  // What is left has q = 1 up to rounding: kept for sure (initialised above).
}

std::vector<AliasEntry> buildAliasTable(const std::vector<double>& weights, const std::string& what) {
  if (weights.size() >= 0xffffffffull) throw Error(what + ": too many outcomes");
  std::vector<AliasEntry> t(weights.size());
  buildAliasTable(weights.data(), uint32_t(weights.size()), t.data(), what);
  return t;
}

std::vector<double> aliasProbabilities(const AliasEntry* table, uint32_t k) {
  std::vector<double> p(k, 0.0);
  for (uint32_t s = 0; s < k; ++s) {
    const double keep = table[s].threshold == 0xffffffffu ? 1.0 : double(table[s].threshold) / kTwo32;
    p[s] += keep / k;
    if (table[s].alias < k) p[table[s].alias] += (1.0 - keep) / k;
  }
  return p;
}

uint64_t aliasTableStart(const CompressedMatrix& m, uint32_t row) {
  const uint32_t r = row / m.blockSize;
  const uint64_t blocks = m.blockRowStart[r + 1] - m.blockRowStart[r];
  return uint64_t(m.blockSize) * m.blockRowStart[r] + uint64_t(row - r * m.blockSize) * blocks;
}

uint64_t aliasTableEntries(const CompressedMatrix& m) {
  if (m.n == 0 || m.blockRowStart.size() != m.blockRows + 1ull) return 0;
  const uint32_t last = m.n - 1;
  return aliasTableStart(m, last) + (m.blockRowStart[last / m.blockSize + 1] - m.blockRowStart[last / m.blockSize]);
}

namespace {

float lum(float r, float g, float b) { return (0.2126f * std::abs(r) + 0.7152f * std::abs(g)) + 0.0722f * std::abs(b); }

// Code e of block row `row`'s slice of the block at `words`.
uint32_t code(const CompressedMatrix& m, const uint32_t* words, uint32_t row, uint32_t e) {
  const uint32_t B = m.blockSize;
  return blockCode(words, (row % B) * B + e);
}

// float(1 / 255), the shader's constant (bits 0x3b808081).
constexpr float kInv255 = 1.0f / 255.0f;

}  // namespace

void rowSliceWeights(const CompressedMatrix& m, uint64_t block, uint32_t row, float* weight) {
  const uint32_t B = m.blockSize;
  const uint32_t* words = m.blockWords(block);
  const BlockMap map = decodeBlockMap(words);
  // The shader's operations, one by one (no contraction on either side).
  const float S = lum(map.scale.r, map.scale.g, map.scale.b), O = lum(map.offset.r, map.offset.g, map.offset.b);
  const uint32_t firstColumn = m.blockColumn[block] * B;
  for (uint32_t e = 0; e < B; ++e) {
    if (firstColumn + e >= m.n) {
      weight[e] = 0;
      continue;
    }
    const float t = float(code(m, words, row, e)) * kInv255;
    const float u = t * t;
    weight[e] = S * u + O * t;
  }
}

glm::vec3 decodeEntryWithoutColumn(const CompressedMatrix& m, uint64_t block, uint32_t row, uint32_t e) {
  const uint32_t* words = m.blockWords(block);
  const auto [scale, offset] = decodeBlockMap(words);
  const float t = float(code(m, words, row, e)) * kInv255;
  const float u = t * t;
  const glm::vec3 chroma = blockRowChroma(words, m.blockSize, row % m.blockSize);
  glm::vec3 v;
  for (int c = 0; c < 3; ++c) {
    const float mapped = scale[c] * u + offset[c] * t;
    v[c] = (m.rowColour[size_t(row) * 4 + c] * m.globalScale) * (mapped * chroma[c]);
  }
  return v;
}

RowAliasTables buildRowAliasTables(const CompressedMatrix& m, unsigned jobs, const Progress& progress) {
  checkMatrix(m);
  RowAliasTables t;
  t.n = m.n;
  t.blockSize = m.blockSize;
  t.rowWeight.assign(m.n, 0.0f);
  t.entries.resize(aliasTableEntries(m));
  const unsigned threads = jobs ? jobs : std::max(1u, std::thread::hardware_concurrency());
  tbb::task_arena arena{int(threads)};
  std::atomic<uint32_t> done{0};
  std::atomic<bool> cancelled{false};
  progress("alias tables", 0);
  arena.execute([&] {
    tbb::parallel_for(uint32_t(0), m.blockRows, [&](uint32_t r) {
      if (cancelled.load(std::memory_order_relaxed)) return;
      if (progress.cancelled()) {
        cancelled = true;
        return;
      }
      const uint32_t B = m.blockSize, first = m.blockRowStart[r], K = m.blockRowStart[r + 1] - first;
      std::vector<double> weights(K);
      float w[16];
      for (uint32_t row = r * B; row < std::min(m.n, (r + 1) * B); ++row) {
        double rowSum = 0;
        for (uint32_t k = 0; k < K; ++k) {
          rowSliceWeights(m, first + k, row, w);
          double s = 0;
          for (uint32_t e = 0; e < B; ++e) s += w[e];
          weights[k] = s;
          rowSum += s;
        }
        t.rowWeight[row] = float(rowSum);
        if (K > 0)
          buildAliasTable(weights.data(), K, t.entries.data() + aliasTableStart(m, row),
                          "alias table of row " + std::to_string(row));
      }
      const uint32_t d = done.fetch_add(1) + 1;
      if (d % 64 == 0) progress("alias tables", double(d) / m.blockRows);
    });
  });
  if (cancelled) throw Cancelled();
  progress("alias tables", 1);
  return t;
}

std::string checkRowAliasTables(const RowAliasTables& t, const CompressedMatrix& m) {
  if (t.n != m.n) return "alias tables for " + std::to_string(t.n) + " patches, the matrix has " + std::to_string(m.n);
  if (t.blockSize != m.blockSize)
    return "alias tables for blocks of " + std::to_string(t.blockSize) + ", the matrix has " +
           std::to_string(m.blockSize);
  if (m.n == 0) return "alias tables for a matrix without patches";
  if (std::string problem = validate(m); !problem.empty())
    return "alias tables for an inconsistent matrix (" + problem + ")";
  if (t.rowWeight.size() != t.n)
    return std::to_string(t.rowWeight.size()) + " alias-table row weights for " + std::to_string(t.n) + " rows";
  const uint64_t expected = aliasTableEntries(m);
  if (t.entries.size() != expected)
    return std::to_string(t.entries.size()) + " alias-table entries, the matrix needs " + std::to_string(expected);
  for (uint32_t i = 0; i < t.n; ++i) {
    if (!(std::isfinite(t.rowWeight[i]) && t.rowWeight[i] >= 0))
      return "alias-table row weight " + std::to_string(i) + " is " + std::to_string(t.rowWeight[i]);
    const uint32_t r = i / m.blockSize, K = m.blockRowStart[r + 1] - m.blockRowStart[r];
    const AliasEntry* e = t.entries.data() + aliasTableStart(m, i);
    for (uint32_t k = 0; k < K; ++k) {
      if (e[k].alias >= K)
        return "alias table of row " + std::to_string(i) + ": alias " + std::to_string(e[k].alias) + " of " +
               std::to_string(K) + " blocks";
      if (e[k].threshold == 0xffffffffu && e[k].alias != k)
        return "alias table of row " + std::to_string(i) + ": a sure outcome with an alias";
    }
  }
  return "";
}

}  // namespace bounce::bake
