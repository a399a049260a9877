#include "engine/bake/temporal.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/error.h"

namespace bounce::bake {
namespace {

float luminance(glm::vec3 v) { return (0.2126f * std::abs(v.x) + 0.7152f * std::abs(v.y)) + 0.0722f * std::abs(v.z); }

}  // namespace

void checkTemporalOptions(const TemporalOptions& o) {
  if (o.samples < 1 || o.samples > 256)
    throw Error("temporal GI: " + std::to_string(o.samples) + " samples per patch, expected 1..256");
  if (!(o.blend >= 0.0f && o.blend <= 0.999f))
    throw Error("temporal GI: blend " + std::to_string(o.blend) + ", expected 0..0.999");
}

uint32_t settleFrames(const TemporalOptions& o) {
  // 1 / (1 - w) in float like the shader; a reaches 1 - w on the frame with n + 1 >= 1 / (1 - w).
  const float frames = 1.0f / (1.0f - o.blend);
  return std::max(1u, uint32_t(std::ceil(frames - 1e-3f)));
}

TemporalControl temporalControl(float previousAccumulated, float change, float blend, bool history) {
  TemporalControl c;
  c.change = change;
  if (history) {
    c.blend = std::max(std::max(1.0f / (previousAccumulated + 1.0f), std::min(1.0f, kChangeGain * change)),
                       1.0f - blend);
  }
  c.accumulated = 1.0f / c.blend;
  return c;
}

float primaryChange(const std::vector<glm::vec3>& b0, const std::vector<glm::vec3>& previous) {
  double diff = 0, now = 0, before = 0;
  for (size_t j = 0; j < b0.size(); ++j) {
    diff += luminance(b0[j] - previous[j]);
    now += luminance(b0[j]);
    before += luminance(previous[j]);
  }
  const double d = std::max(now, before);
  return d > 0 ? float(diff / d) : 0.0f;
}

uint32_t temporalHash(uint32_t x) {
  // "lowbias32" (C. Wellons' hash prospector): a bijection with good avalanche.
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

uint32_t temporalRandom(uint32_t seed, uint32_t patch, uint32_t frame, uint32_t counter) {
  uint32_t k = temporalHash(seed ^ 0xa511e9b3u);
  k = temporalHash(k ^ patch);
  k = temporalHash(k ^ (frame * 0x9e3779b9u + 0x632be5abu));
  return temporalHash(k + counter * 0x85ebca6bu);
}

glm::vec3 estimateRow(const CompressedMatrix& m, const RowAliasTables& t, uint32_t row,
                      const std::vector<glm::vec3>& xColoured, uint32_t samples, uint32_t seed, uint32_t frame) {
  const float R = t.rowWeight[row];
  const uint32_t B = m.blockSize, r = row / B, first = m.blockRowStart[r], K = m.blockRowStart[r + 1] - first;
  if (R == 0.0f || K == 0) return glm::vec3(0);
  const AliasEntry* table = t.entries.data() + aliasTableStart(m, row);
  float w[16];
  glm::vec3 acc(0);
  for (uint32_t s = 0; s < samples; ++s) {
    const uint32_t r1 = temporalRandom(seed, row, frame, 3 * s), r2 = temporalRandom(seed, row, frame, 3 * s + 1),
                   r3 = temporalRandom(seed, row, frame, 3 * s + 2);
    const uint32_t slot = sampleAlias(table, K, r1, r2);
    const uint64_t block = first + slot;
    rowSliceWeights(m, block, row, w);
    float total = 0;
    for (uint32_t e = 0; e < B; ++e) total += w[e];
    if (!(total > 0.0f)) continue;  // (a block of zero weight for this row is never chosen)
    const float target = float(r3 >> 8) * (1.0f / 16777216.0f) * total;
    uint32_t pick = 0;
    float cum = 0;
    for (uint32_t e = 0; e < B; ++e) {
      if (w[e] > 0.0f) pick = e;
      cum += w[e];
      if (target < cum && w[e] > 0.0f) break;
    }
    const uint32_t col = m.blockColumn[block] * B + pick;
    acc += (decodeEntryWithoutColumn(m, block, row, pick) / w[pick]) * xColoured[col];
  }
  return acc * (R / float(samples));
}

TemporalEstimator::TemporalEstimator(const CompressedMatrix& m, const RowAliasTables& t, const TemporalOptions& o)
    : m_(m), t_(t), o_(o) {
  checkTemporalOptions(o);
  if (std::string problem = checkRowAliasTables(t, m); !problem.empty()) throw Error("temporal GI: " + problem);
  h_.assign(m.n, glm::vec3(0));
  previous_.assign(m.n, glm::vec3(0));
  y_.assign(m.n, glm::vec3(0));
}

const std::vector<glm::vec3>& TemporalEstimator::step(const std::vector<glm::vec3>& b0) {
  if (b0.size() != m_.n)
    throw Error("temporal GI: primary radiosity of " + std::to_string(b0.size()) + " patches for " +
                std::to_string(m_.n));
  const bool history = frame_ > 0;
  control_ = temporalControl(control_.accumulated, history ? primaryChange(b0, previous_) : 0.0f, o_.blend, history);
  const float keep = 1.0f - control_.blend;
  // y times the column colour factors (as gi_temporal_prep.comp writes it).
  for (uint32_t j = 0; j < m_.n; ++j) {
    const glm::vec3 c(m_.columnColour[size_t(j) * 4], m_.columnColour[size_t(j) * 4 + 1],
                      m_.columnColour[size_t(j) * 4 + 2]);
    y_[j] = (history ? b0[j] - keep * previous_[j] : b0[j]) * c;
  }
  for (uint32_t i = 0; i < m_.n; ++i) {
    const glm::vec3 est = estimateRow(m_, t_, i, y_, o_.samples, o_.seed, frame_);
    h_[i] = history ? keep * h_[i] + est : est;
  }
  previous_ = b0;
  ++frame_;
  return h_;
}

CompressedMatrix syntheticBlockMatrix(uint32_t n, uint32_t blockSize, uint32_t band, uint32_t seed,
                                      const std::vector<uint32_t>& zeroRows, uint32_t emptyBlockRow) {
  if (n == 0 || (blockSize != 8 && blockSize != 16)) throw Error("synthetic matrix: bad size");
  CompressedMatrix m;
  m.n = n;
  m.blockSize = blockSize;
  m.blockRows = (n + blockSize - 1) / blockSize;
  m.globalScale = 1.0f / 1024.0f;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<bool> zero(n, false);
  for (uint32_t r : zeroRows)
    if (r < n) zero[r] = true;
  m.blockRowStart.push_back(0);
  const uint32_t W = m.wordsPerBlock();
  for (uint32_t r = 0; r < m.blockRows; ++r) {
    if (r != emptyBlockRow) {
      const uint32_t lo = r >= band ? r - band : 0, hi = std::min(m.blockRows - 1, r + band);
      for (uint32_t c = lo; c <= hi; ++c) {
        m.blockColumn.push_back(c);
        const size_t at = m.blockData.size();
        m.blockData.resize(at + W, 0);
        // Scales of a few hundred (entries up to about 1 after the global scale), small
        // offsets that may be negative (as fitted maps can be).
        float s[3], o[3];
        for (int k = 0; k < 3; ++k) {
          s[k] = 50.0f + 400.0f * unit(rng);
          o[k] = -5.0f + 20.0f * unit(rng);
        }
        encodeBlockMap({glm::vec3(s[0], s[1], s[2]), glm::vec3(o[0], o[1], o[2])}, &m.blockData[at]);
        for (uint32_t i = 0; i < blockSize; ++i)
          for (uint32_t j = 0; j < blockSize; ++j) {
            const uint32_t row = r * blockSize + i, e = i * blockSize + j;
            // Wide dynamic range: most codes small, a few large, some zero.
            const float v = unit(rng);
            uint32_t q = v < 0.2f ? 0u : uint32_t(255.0f * std::pow(unit(rng), 3.0f));
            if (row >= n || zero[row]) q = 0;
            m.blockData[at + BOUNCE_BLOCK_CODE_WORD + e / 4] |= q << (8 * (e % 4));
          }
      }
    }
    m.blockRowStart.push_back(uint32_t(m.blockColumn.size()));
  }
  m.rowColour.resize(size_t(n) * 4, 0.0f);
  m.columnColour.resize(size_t(n) * 4, 0.0f);
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      m.rowColour[size_t(i) * 4 + c] = 0.5f + unit(rng);
      m.columnColour[size_t(i) * 4 + c] = 0.5f + unit(rng);
    }
  return m;
}

}  // namespace bounce::bake
