#include "engine/bake/compression.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "engine/bake/products.h"
#include "engine/error.h"

namespace bounce::bake {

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

namespace {

void checkFormFactorsFit(const SparseMatrix& F, uint32_t n, const char* what) {
  if (F.rows != n || F.rowStart.size() != size_t(n) + 1 || F.column.size() != F.value.size() ||
      F.rowStart.back() != F.value.size())
    throw Error(std::string(what) + ": form factors of " + std::to_string(F.rows) + " rows for " + std::to_string(n) +
                " patches, or inconsistent rows");
  for (uint32_t c : F.column)
    if (c >= n) throw Error(std::string(what) + ": a form factor in column " + std::to_string(c) + " of " + std::to_string(n));
}

// IEEE half from float, rounding to nearest even; |f| <= 65504 and no NaN (the caller clamps).
uint16_t floatToHalf(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint32_t sign = (x >> 16) & 0x8000u, magnitude = x & 0x7fffffffu;
  if (magnitude < 0x38800000u)  // below 2^-14: a half subnormal, in units of 2^-24
    return uint16_t(sign | uint32_t(std::nearbyint(std::abs(f) * 16777216.0f)));
  uint32_t h = (magnitude - 0x38000000u) >> 13;  // rebias 127 -> 15, 23 -> 10 mantissa bits
  const uint32_t rest = magnitude & 0x1fffu;
  if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;
  return uint16_t(sign | h);
}

float halfToFloat(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000u) << 16, exponent = (h >> 10) & 0x1fu, mantissa = h & 0x3ffu;
  float magnitude;
  if (exponent == 0)
    magnitude = std::ldexp(float(mantissa), -24);
  else if (exponent == 31)
    magnitude = mantissa ? NAN : INFINITY;
  else
    magnitude = std::ldexp(float(mantissa | 0x400u), int(exponent) - 25);
  uint32_t x;
  std::memcpy(&x, &magnitude, 4);
  x |= sign;
  std::memcpy(&magnitude, &x, 4);
  return magnitude;
}

constexpr float kHalfMax = 65504.0f;
constexpr float kHalfMinNormal = 6.103515625e-05f;  // 2^-14
// globalScale = largest entry / kScaleTop: the largest block's scales sit near kScaleTop,
// with room above for least-squares scales that exceed the block maximum (colour channels
// above the mean), and blocks down to 2^-14 / kScaleTop = 6e-8 of the largest entry keep full
// half precision (smaller ones are negligible and stored as zero, so no half subnormals reach
// the GPU).
constexpr float kScaleTop = 1024.0f;
// The floor of the entry weights, relative to the block's largest entry (measured: 0.01 gave
// the lowest mean error on Sponza and the Cornell Box, 1.7 % -> 1.2 % and 2.1 % -> 1.7 %).
constexpr double kEntryFloor = 0.01;

void checkBlockSize(uint32_t b, const char* what) {
  if (b != 8 && b != 16)
    throw Error(std::string(what) + ": block size " + std::to_string(b) + ", expected 8 or 16");
}

unsigned threadCount(unsigned jobs) {
  return jobs ? jobs : std::max(1u, std::thread::hardware_concurrency());
}

// One block's encoding: codes from the channel mean, then alternately the least-squares map of
// each channel (value_c = g (s_c u + o_c t), t = q/255, u = t^2; each block row weighted by
// 1 / its matrix row's magnitude squared, so the error is small relative to each receiver's
// light, not only to the block's largest entries) and the best code of each entry for that
// map. With a scale alone, colour that varies inside a block was the format's main error
// (about 5 % mean in the Cornell Box); a constant offset instead of o_c t gave zero entries a
// value and leaked light into shadowed patches (Sponza: 14 % mean error, up to 8x on unlit
// patches; with o_c t: 2.4 %).
class BlockEncoder {
 public:
  BlockEncoder(uint32_t b, float globalScale) : b_(b), g_(globalScale), q_(b * b) {}

  // v: the block's entries (3 channels, B*B each, row-major, zero padded, >= 0); weight: one
  // per block row. Writes wordsPerBlock words; false if the block is (numerically) zero.
  bool encode(const float* v, const double* weight, uint32_t* words) {
    const uint32_t bb = b_ * b_;
    float largestMean = 0;
    for (uint32_t e = 0; e < bb; ++e)
      largestMean = std::max(largestMean, (v[e] + v[bb + e] + v[2 * bb + e]) / 3);
    if (!(largestMean > 0)) return false;
    // Two candidates: every row's chroma neutral (the block's map alone carries its colour) and
    // every row's nearest chroma; the one with the smaller weighted error is kept. Where the
    // row and column factors already hold the colour, snapping rows to the multipliers only
    // adds their rounding (measured, closed box, point light: 0.13 -> 0.17 % with chroma
    // always on).
    // A block whose rows all snap to neutral bytes has one candidate.
    double neutral = 0, chroma = 0;
    const bool okNeutral = encodeWith(v, weight, false, words, neutral);
    if (!chooseChroma(v)) return okNeutral;
    candidate_.resize(3 + bb / 4 + b_ / 4);
    const bool okChroma = encodeWith(v, weight, true, candidate_.data(), chroma);
    if (okChroma && (!okNeutral || chroma < neutral)) {
      std::copy(candidate_.begin(), candidate_.end(), words);
      return true;
    }
    return okNeutral;
  }

 private:
  // Each block row's chroma (its entries' summed colour, r and b against g, over the whole
  // block's, which the map carries: the nearest chromaMultiplier) into tint_; whether any
  // row's is not neutral.
  bool chooseChroma(const float* v) {
    const uint32_t bb = b_ * b_;
    tint_.assign(b_, 0);
    rowSum_.assign(3 * b_, 0.0);
    double block[3] = {0, 0, 0};
    for (uint32_t i = 0; i < b_; ++i)
      for (int c = 0; c < 3; ++c) {
        for (uint32_t j = 0; j < b_; ++j) rowSum_[3 * i + c] += v[c * bb + i * b_ + j];
        block[c] += rowSum_[3 * i + c];
      }
    bool any = false;
    for (uint32_t i = 0; i < b_; ++i) {
      const double* sum = &rowSum_[3 * i];
      if (!(sum[0] > 0 && sum[1] > 0 && sum[2] > 0)) continue;
      const int r = nearestChroma(sum[0] / sum[1] * block[1] / block[0]),
                bl = nearestChroma(sum[2] / sum[1] * block[1] / block[2]);
      tint_[i] = uint8_t((r & 15) | (bl & 15) << 4);
      any = any || tint_[i] != 0;
    }
    return any;
  }

  // One candidate encoding, with tint_'s chroma bytes (useChroma) or neutral ones; error: sum over entries of the fit's weight times the squared
  // difference of the decoded entry (chroma included) from v, over the channels.
  bool encodeWith(const float* v, const double* weight, bool useChroma, uint32_t* words, double& error) {
    const uint32_t bb = b_ * b_;
    const float* original = v;
    // The chroma is divided out of the entries before the map is fitted.
    vd_.assign(v, v + 3 * bb);
    chroma_.assign(b_, 0);
    if (useChroma) chroma_ = tint_;
    for (uint32_t i = 0; i < b_; ++i) {
      if (chroma_[i] == 0) continue;
      for (uint32_t j = 0; j < b_; ++j) {
        vd_[i * b_ + j] /= chromaMultiplier(chroma_[i]);
        vd_[2 * bb + i * b_ + j] /= chromaMultiplier(chroma_[i] >> 4);
      }
    }
    v = vd_.data();
    float largestMean = 0;
    for (uint32_t e = 0; e < bb; ++e)
      largestMean = std::max(largestMean, (v[e] + v[bb + e] + v[2 * bb + e]) / 3);
    if (!(largestMean > 0)) return false;
    for (uint32_t e = 0; e < bb; ++e) {
      const float mean = (v[e] + v[bb + e] + v[2 * bb + e]) / 3;
      q_[e] = uint8_t(std::lround(255.0 * std::sqrt(double(mean) / largestMean)));
    }
    float scale[3], offset[3];
    for (int round = 0; round < 3; ++round) {
      fitMap(v, weight, scale, offset);
      if (round < 2) fitCodes(v, scale, offset);
    }
    bool any = false;
    for (int c = 0; c < 3; ++c) any = any || scale[c] != 0 || offset[c] != 0;
    if (!any) return false;
    // fitMap's entry weights, from the entries as given.
    float largest = 0;
    for (uint32_t e = 0; e < bb; ++e)
      largest = std::max(largest, (original[e] + original[bb + e] + original[2 * bb + e]) / 3);
    error = 0;
    for (uint32_t e = 0; e < bb; ++e) {
      const double mean = double(original[e] + original[bb + e] + original[2 * bb + e]) / 3;
      const double w = weight[e / b_] / (mean + kEntryFloor * double(largest) + 1e-300);
      const double t = q_[e] / 255.0, u = t * t;
      const uint8_t k = chroma_[e / b_];
      const double m[3] = {chromaMultiplier(k), 1.0, chromaMultiplier(k >> 4)};
      for (int c = 0; c < 3; ++c) {
        const double d = double(g_) * (scale[c] * u + offset[c] * t) * m[c] - original[c * bb + e];
        error += w * d * d;
      }
    }
    words[0] = uint32_t(floatToHalf(scale[0])) | uint32_t(floatToHalf(scale[1])) << 16;
    words[1] = uint32_t(floatToHalf(scale[2])) | uint32_t(floatToHalf(offset[0])) << 16;
    words[2] = uint32_t(floatToHalf(offset[1])) | uint32_t(floatToHalf(offset[2])) << 16;
    for (uint32_t w = 0; w < bb / 4; ++w)
      words[3 + w] = uint32_t(q_[4 * w]) | uint32_t(q_[4 * w + 1]) << 8 | uint32_t(q_[4 * w + 2]) << 16 |
                     uint32_t(q_[4 * w + 3]) << 24;
    for (uint32_t w = 0; w < b_ / 4; ++w)
      words[3 + bb / 4 + w] = uint32_t(chroma_[4 * w]) | uint32_t(chroma_[4 * w + 1]) << 8 |
                              uint32_t(chroma_[4 * w + 2]) << 16 | uint32_t(chroma_[4 * w + 3]) << 24;
    return true;
  }

  // The signed index n (-8..7) whose chromaMultiplier is nearest to ratio in log.
  static int nearestChroma(double ratio) {
    int best = 0;
    double bestError = 1e300;
    for (int n = -8; n <= 7; ++n)
      if (const double e = std::abs(std::log(ratio / chromaMultiplier(uint32_t(n)))); e < bestError)
        bestError = e, best = n;
    return best;
  }

  static float toHalfRange(double x) {
    float f = float(std::clamp(x, double(-kHalfMax), double(kHalfMax)));
    if (std::abs(f) < kHalfMinNormal) f = 0;  // no half subnormals reach the GPU
    return halfToFloat(floatToHalf(f));
  }

  // Weighted least squares per channel of v_c ~ g (s_c u + o_c): the 2 x 2 normal equations,
  // solved for s and o (or s alone with o = 0 when the codes do not vary), rounded to half.
  void fitMap(const float* v, const double* weight, float* scale, float* offset) {
    // Entry weights: the row's, times 1 / (the entry's channel mean + a floor): closer to
    // relative error per entry, so that small entries (far or dim senders) keep their colour
    // and not only the block's largest ones.
    const uint32_t bb = b_ * b_;
    float largest = 0;
    for (uint32_t e = 0; e < bb; ++e) largest = std::max(largest, (v[e] + v[bb + e] + v[2 * bb + e]) / 3);
    w_.resize(bb);
    for (uint32_t e = 0; e < bb; ++e)
      w_[e] = weight[e / b_] / (double(v[e] + v[bb + e] + v[2 * bb + e]) / 3 + kEntryFloor * double(largest) + 1e-300);
    // Basis u = t^2 and t (t = q / 255): both vanish at q = 0, so an entry coded 0 is exactly
    // zero and a block's colour term never leaks light between patches that do not see each
    // other.
    double suu = 0, sut = 0, stt = 0;
    for (uint32_t e = 0; e < bb; ++e) {
      const double t = q_[e] / 255.0, u = t * t;
      suu += w_[e] * u * u, sut += w_[e] * u * t, stt += w_[e] * t * t;
    }
    const double det = suu * stt - sut * sut;
    for (int c = 0; c < 3; ++c) {
      double suv = 0, stv = 0;
      for (uint32_t e = 0; e < bb; ++e) {
        const double t = q_[e] / 255.0, u = t * t, x = v[c * bb + e];
        suv += w_[e] * u * x, stv += w_[e] * t * x;
      }
      double a = 0, o = 0;
      if (det > 1e-12 * suu * stt) {
        a = (suv * stt - sut * stv) / det;
        o = (suu * stv - sut * suv) / det;
      } else if (suu > 0) {
        a = suv / suu;
      }
      scale[c] = toHalfRange(a / g_);
      offset[c] = toHalfRange(o / g_);
    }
  }

  // Per entry: the code q minimising sum_c (g (s_c u(q) + o_c t(q)) - v_c)^2, searched around
  // the optimum of the pure u term, and 0 (an exact zero) as a candidate.
  void fitCodes(const float* v, const float* scale, const float* offset) {
    const double aa = double(scale[0]) * scale[0] + double(scale[1]) * scale[1] + double(scale[2]) * scale[2];
    if (!(aa > 0)) return;
    const uint32_t bb = b_ * b_;
    for (uint32_t e = 0; e < bb; ++e) {
      double target[3], best = 0;
      for (int c = 0; c < 3; ++c) {
        target[c] = v[c * bb + e] / double(g_);
        best += scale[c] * target[c];
      }
      best /= aa;
      const int centre = int(std::lround(255.0 * std::sqrt(std::clamp(best, 0.0, 1.0))));
      auto error = [&](int q) {
        const double t = q / 255.0, u = t * t;
        double err = 0;
        for (int c = 0; c < 3; ++c) {
          const double d = scale[c] * u + offset[c] * t - target[c];
          err += d * d;
        }
        return err;
      };
      int bestCode = 0;
      double bestError = error(0);
      for (int q = std::max(1, centre - 6); q <= std::min(255, centre + 6); ++q)
        if (const double err = error(q); err < bestError) bestError = err, bestCode = q;
      q_[e] = uint8_t(bestCode);
    }
  }

  uint32_t b_;
  float g_;
  std::vector<uint8_t> q_;
  std::vector<double> w_;
  std::vector<float> vd_;       // the block's entries with each row's chroma divided out
  std::vector<uint8_t> chroma_;  // one byte per block row, of the candidate being encoded
  std::vector<uint8_t> tint_;    // chooseChroma()'s bytes
  std::vector<double> rowSum_;   // per block row and channel
  std::vector<uint32_t> candidate_;  // the chroma candidate's words
};

void decodeHeader(const uint32_t* words, float* scale, float* offset) {
  scale[0] = halfToFloat(uint16_t(words[0]));
  scale[1] = halfToFloat(uint16_t(words[0] >> 16));
  scale[2] = halfToFloat(uint16_t(words[1]));
  offset[0] = halfToFloat(uint16_t(words[1] >> 16));
  offset[1] = halfToFloat(uint16_t(words[2]));
  offset[2] = halfToFloat(uint16_t(words[2] >> 16));
}

void checkDense(const DenseRGB& m, const char* what) {
  const size_t nn = size_t(m.n) * m.n;
  for (int c = 0; c < 3; ++c)
    if (m.channel[c].size() != nn)
      throw Error(std::string(what) + ": a " + std::to_string(m.n) + " x " + std::to_string(m.n) +
                  " matrix with " + std::to_string(m.channel[c].size()) + " entries in channel " +
                  std::to_string(c));
}

void checkCompressed(const CompressedMatrix& m, const char* what) {
  checkBlockSize(m.blockSize, what);
  const std::string where = std::string(what) + ": compressed matrix ";
  if (m.blockRows != (uint64_t(m.n) + m.blockSize - 1) / m.blockSize)
    throw Error(where + "has " + std::to_string(m.blockRows) + " block rows for " + std::to_string(m.n) +
                " patches in blocks of " + std::to_string(m.blockSize));
  if (!std::isfinite(m.globalScale) || m.globalScale <= 0)
    throw Error(where + "has global scale " + std::to_string(m.globalScale));
  if (m.blockRowStart.size() != size_t(m.blockRows) + 1 || m.blockRowStart.front() != 0 ||
      m.blockRowStart.back() != m.blockColumn.size() ||
      m.blockData.size() != m.blockColumn.size() * uint64_t(m.wordsPerBlock()))
    throw Error(where + "has inconsistent block tables");
  if (m.rowColour.size() != size_t(m.n) * 4 || m.columnColour.size() != size_t(m.n) * 4)
    throw Error(where + "has colour factors for " + std::to_string(m.rowColour.size() / 4) + " / " +
                std::to_string(m.columnColour.size() / 4) + " patches, not " + std::to_string(m.n));
  for (uint32_t r = 0; r < m.blockRows; ++r) {
    if (m.blockRowStart[r] > m.blockRowStart[r + 1]) throw Error(where + "has block rows out of order");
    for (uint32_t k = m.blockRowStart[r]; k < m.blockRowStart[r + 1]; ++k)
      if (m.blockColumn[k] >= m.blockRows)
        throw Error(where + "has block column " + std::to_string(m.blockColumn[k]) + " of " +
                    std::to_string(m.blockRows));
  }
}

// Code e (row-major) of an encoded block.
uint32_t codeAt(const uint32_t* words, uint32_t e) { return (words[3 + e / 4] >> (8 * (e % 4))) & 0xffu; }

// Adds, per row of one encoded block, sum_j columnColour_c(j) g (s_c u_j + o_c t_j): the
// decoded row sum without the row's own colour factor. colour: the block's first column's 4
// floats; columns: the block's columns inside the matrix.
void addDecodedRowSums(const uint32_t* words, uint32_t b, float g, const float* colour, uint32_t columns,
                       glm::dvec3* sum) {
  float scale[3], offset[3];
  decodeHeader(words, scale, offset);
  for (uint32_t i = 0; i < b; ++i) {
    const glm::vec3 chroma = blockRowChroma(words, b, i);
    for (uint32_t j = 0; j < columns; ++j) {
      const double t = codeAt(words, i * b + j) / 255.0;
      for (int c = 0; c < 3; ++c)
        sum[i][c] += double(colour[j * 4 + c]) * g * (scale[c] * t * t + offset[c] * t) * chroma[c];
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

}  // namespace

glm::vec3 blockRowChroma(const uint32_t* words, uint32_t blockSize, uint32_t row) {
  const uint32_t byte = (words[3 + blockSize * blockSize / 4 + row / 4] >> (8 * (row % 4))) & 0xffu;
  return {chromaMultiplier(byte), 1.0f, chromaMultiplier(byte >> 4)};
}

void checkDropBudget(double budget, const char* what) {
  if (!validDropBudget(budget))
    throw Error(std::string(what) + ": drop budget " + std::to_string(budget) + ", expected 0 to " +
                std::to_string(kMaxDropBudget) + " (the share of a receiver's light its dropped blocks may carry)");
}

CompressedMatrix compressMatrix(const DenseRGB& m, uint32_t blockSize, unsigned jobs, double dropBudget,
                                float scaleFloor) {
  checkBlockSize(blockSize, "compress");
  checkDense(m, "compress");
  checkDropBudget(dropBudget, "compress");
  const uint32_t n = m.n, b = blockSize, rows = (n + b - 1) / b;
  CompressedMatrix out;
  out.n = n;
  out.blockSize = b;
  out.blockRows = rows;
  tbb::task_arena arena{int(threadCount(jobs))};

  // Largest entry and each row's magnitude (sum of its channel means: a receiver's light for
  // a uniform input).
  std::vector<double> rowMagnitude(n);
  float largest = 0, smallest = 0;
  bool finite = true;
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
        rowMagnitude[i] = sum / 3;
        rowExtremes[i] = e;
      }
    });
    for (const Extremes& e : rowExtremes) {
      largest = std::max(largest, e.largest);
      smallest = std::min(smallest, e.smallest);
      finite = finite && e.finite;
    }
  });
  if (!finite) throw Error("compress: the matrix has non-finite entries");
  // Entries are >= 0 (a sum of non-negative light paths); rounding can leave tiny negatives,
  // which become zero. Anything larger is not a transport matrix.
  if (smallest < -1e-5f * largest)
    throw Error("compress: the matrix has an entry " + std::to_string(smallest) +
                " < 0 (largest " + std::to_string(largest) + ")");
  // Receiver and sender colour factors: alternately, each row's and each column's channel sums
  // over its channel-mean sum (of the matrix with the other side's factors divided out).
  std::vector<glm::dvec3> rowF(n, glm::dvec3(1)), colF(n, glm::dvec3(1));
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
  out.rowColour.assign(size_t(n) * 4, 0.0f);
  out.columnColour.assign(size_t(n) * 4, 0.0f);
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      out.rowColour[size_t(i) * 4 + c] = float(rowF[i][c]);
      out.columnColour[size_t(i) * 4 + c] = float(colF[i][c]);
    }
  // Entries with the factors divided out are what the blocks encode.
  float largestNormalised = 0;
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j)
      for (int c = 0; c < 3; ++c)
        largestNormalised = std::max(largestNormalised, float(std::max(m.channel[c][size_t(i) * n + j], 0.0f) /
                                                              (out.rowColour[size_t(i) * 4 + c] * out.columnColour[size_t(j) * 4 + c])));
  largest = std::max(largestNormalised, std::isfinite(scaleFloor) ? scaleFloor : 0.0f);
  out.globalScale = largest > 0 ? largest / kScaleTop : 1.0f;
  double meanMagnitude = 0;
  for (double r : rowMagnitude) meanMagnitude += r;
  meanMagnitude = n ? meanMagnitude / n : 0;

  const uint32_t words = out.wordsPerBlock();
  std::vector<std::vector<uint32_t>> rowColumns(rows), rowWords(rows);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, rows, 1), [&](const tbb::blocked_range<uint32_t>& r) {
      BlockEncoder encoder(b, out.globalScale);
      std::vector<float> v(3 * b * b);
      std::vector<double> weight(b);
      std::vector<uint32_t> blockWords(words);
      std::vector<double> segment;  // blockRowSums()
      std::vector<glm::dvec3> rowSum, decodedSum;
      std::vector<char> dropped;
      for (uint32_t br = r.begin(); br < r.end(); ++br) {
        blockRowSums(m, br, b, segment, rowSum);
        dropped.assign(rows, 0);
        if (dropBudget > 0) chooseDroppedBlocks(segment, rowSum, b, dropBudget, dropped);
        decodedSum.assign(b, glm::dvec3(0));
        for (uint32_t i = 0; i < b; ++i) {
          const uint32_t row = br * b + i;
          // Rows far below the mean would get all the precision: floor them at 1e-3 of it.
          const double magnitude = row < n ? std::max(rowMagnitude[row], 1e-3 * meanMagnitude) : 0.0;
          weight[i] = magnitude > 0 ? 1.0 / (magnitude * magnitude) : 0.0;
        }
        for (uint32_t bc = 0; bc < rows; ++bc) {
          if (dropped[bc]) continue;
          bool any = false;
          for (int c = 0; c < 3; ++c)
            for (uint32_t i = 0; i < b; ++i)
              for (uint32_t j = 0; j < b; ++j) {
                const uint32_t row = br * b + i, col = bc * b + j;
                const float x = row < n && col < n ? std::max(m.channel[c][size_t(row) * n + col], 0.0f) /
                                                         (out.rowColour[size_t(row) * 4 + c] *
                                                          out.columnColour[size_t(col) * 4 + c])
                                                   : 0.0f;
                v[(c * b + i) * b + j] = x;
                any = any || x > 0;
              }
          if (!any || !encoder.encode(v.data(), weight.data(), blockWords.data())) continue;
          rowColumns[br].push_back(bc);
          rowWords[br].insert(rowWords[br].end(), blockWords.begin(), blockWords.end());
          addDecodedRowSums(blockWords.data(), b, out.globalScale, &out.columnColour[size_t(bc) * b * 4],
                            std::min(b, n - bc * b), decodedSum.data());
        }
        // Each row's colour factor then makes its decoded sum the exact one, per channel: the
        // light of dropped blocks goes to the row's kept entries in proportion, and the
        // quantisation's bias per row goes too. A uniform input (a furnace) gets its exact
        // result; for any input a row's error from dropping is at most dropBudget x its sum x
        // the largest input. Only this block row's rows are written (other threads read theirs).
        // The correction stays within 0.8-1.25 on the Cornell Box (4.2k patches) and Sponza (5k);
        // one beyond 1/4-4 (a row whose codes decode to almost nothing) would amplify the
        // codes' noise, and is not applied.
        for (uint32_t i = 0; i < b && br * b + i < n; ++i)
          for (int c = 0; c < 3; ++c) {
            const double exact = rowSum[i][c];
            float& factor = out.rowColour[size_t(br * b + i) * 4 + c];
            const double decoded = decodedSum[i][c] * factor;
            if (exact > 0 && decoded > 0 && exact / decoded <= 4 && exact / decoded >= 0.25)
              factor = float(factor * (exact / decoded));
          }
      }
    });
  });
  out.blockRowStart.assign(1, 0);
  for (uint32_t br = 0; br < rows; ++br) {
    out.blockColumn.insert(out.blockColumn.end(), rowColumns[br].begin(), rowColumns[br].end());
    out.blockData.insert(out.blockData.end(), rowWords[br].begin(), rowWords[br].end());
    out.blockRowStart.push_back(uint32_t(out.blockColumn.size()));
  }
  return out;
}

DenseRGB decompressMatrix(const CompressedMatrix& m) {
  checkCompressed(m, "decompress");
  const uint32_t n = m.n, b = m.blockSize;
  DenseRGB out;
  out.n = n;
  for (auto& ch : out.channel) ch.assign(size_t(n) * n, 0.0f);
  for (uint32_t br = 0; br < m.blockRows; ++br)
    for (uint32_t k = m.blockRowStart[br]; k < m.blockRowStart[br + 1]; ++k) {
      const uint32_t* words = m.blockData.data() + uint64_t(k) * m.wordsPerBlock();
      float scale[3], offset[3];
      decodeHeader(words, scale, offset);
      for (uint32_t i = 0; i < b; ++i)
        for (uint32_t j = 0; j < b; ++j) {
          const uint32_t row = br * b + i, col = m.blockColumn[k] * b + j, e = i * b + j;
          if (row >= n || col >= n) continue;
          const float t = float(codeAt(words, e)) / 255.0f;
          const glm::vec3 chroma = blockRowChroma(words, b, i);
          for (int c = 0; c < 3; ++c)
            out.channel[c][size_t(row) * n + col] = m.rowColour[size_t(row) * 4 + c] *
                                                    m.columnColour[size_t(col) * 4 + c] * m.globalScale *
                                                    (scale[c] * (t * t) + offset[c] * t) * chroma[c];
        }
    }
  return out;
}

std::vector<glm::dvec3> multiply(const CompressedMatrix& m, const std::vector<glm::vec3>& x) {
  checkCompressed(m, "multiply");
  if (x.size() != m.n)
    throw Error("multiply: a vector of " + std::to_string(x.size()) + " entries for a compressed " +
                std::to_string(m.n) + " x " + std::to_string(m.n) + " matrix");
  const uint32_t n = m.n, b = m.blockSize;
  std::vector<glm::dvec3> y(n, glm::dvec3(0.0));
  for (uint32_t br = 0; br < m.blockRows; ++br)
    for (uint32_t k = m.blockRowStart[br]; k < m.blockRowStart[br + 1]; ++k) {
      const uint32_t* words = m.blockData.data() + uint64_t(k) * m.wordsPerBlock();
      float s[3], o[3];
      decodeHeader(words, s, o);
      const glm::dvec3 scale = double(m.globalScale) * glm::dvec3(s[0], s[1], s[2]);
      const glm::dvec3 offset = double(m.globalScale) * glm::dvec3(o[0], o[1], o[2]);
      for (uint32_t i = 0; i < b && br * b + i < n; ++i) {
        glm::dvec3 sum(0.0), plain(0.0);
        for (uint32_t j = 0; j < b; ++j) {
          const uint32_t col = m.blockColumn[k] * b + j, e = i * b + j;
          if (col >= n) break;
          const double t = double(codeAt(words, e)) / 255.0;
          const glm::dvec3 xc = glm::dvec3(x[col]) * glm::dvec3(m.columnColour[size_t(col) * 4],
                                                                m.columnColour[size_t(col) * 4 + 1],
                                                                m.columnColour[size_t(col) * 4 + 2]);
          sum += (t * t) * xc;
          plain += t * xc;
        }
        const uint32_t row = br * b + i;
        y[row] += glm::dvec3(m.rowColour[size_t(row) * 4], m.rowColour[size_t(row) * 4 + 1],
                             m.rowColour[size_t(row) * 4 + 2]) *
                  glm::dvec3(blockRowChroma(words, b, i)) * (scale * sum + offset * plain);
      }
    }
  return y;
}

std::vector<glm::dvec3> multiplyTransport(const CompressedMatrix& m, const SparseMatrix& F,
                                          const std::vector<glm::vec3>& x) {
  std::vector<glm::dvec3> y = multiply(m, x);
  if (!m.firstBounceSeparate) return y;
  checkFormFactorsFit(F, m.n, "multiply");
  const std::vector<glm::dvec3> first = multiply(F, x);
  for (uint32_t i = 0; i < m.n; ++i) y[i] += first[i];
  return y;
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
  checkFormFactorsFit(F, T.n, "first bounce");
  for (uint32_t i = 0; i < T.n; ++i)
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k)
      for (int c = 0; c < 3; ++c) {
        float& v = T.channel[c][size_t(i) * T.n + F.column[k]];
        v = std::max(0.0f, v - F.value[k]);
      }
}

CompressionError measureCompressionError(const CompressedMatrix& compressed, const DenseRGB& exact,
                                         const std::vector<std::vector<glm::vec3>>& inputs, const SparseMatrix* F) {
  if (compressed.firstBounceSeparate && !F)
    throw Error("compression error: the matrix leaves the first bounce out and no form factors were given");
  if (compressed.n != exact.n)
    throw Error("compression error: a compressed " + std::to_string(compressed.n) + " x " +
                std::to_string(compressed.n) + " matrix against an exact " + std::to_string(exact.n) +
                " x " + std::to_string(exact.n) + " one");
  std::vector<CompressionError> parts;
  for (const auto& x : inputs)
    parts.push_back(compareLight(F ? multiplyTransport(compressed, *F, x) : multiply(compressed, x), multiply(exact, x)));
  return mergeCompressionErrors(parts);
}

CompressionError compareLight(const std::vector<glm::dvec3>& approx, const std::vector<glm::dvec3>& y) {
  if (approx.size() != y.size())
    throw Error("compare light: " + std::to_string(approx.size()) + " patches against " + std::to_string(y.size()));
  auto norm1 = [](const glm::dvec3& v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); };
  double mean = 0;
  for (const auto& v : y) mean += norm1(v);
  mean = y.empty() ? 0 : mean / double(y.size());
  CompressionError p;
  uint64_t lit = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    const double difference = norm1(approx[i] - y[i]);
    // DBL_MIN keeps an all-zero exact result finite: any difference then reads as huge.
    const double e = difference == 0 ? 0.0 : difference / std::max({norm1(y[i]), 1e-3 * mean, 1e-300});
    p.mean += e;
    p.max = std::max(p.max, e);
    if (norm1(y[i]) >= 0.01 * mean) p.meanLit += e, ++lit;
    p.difference += difference;
    p.light += norm1(y[i]);
  }
  p.samples = y.size();
  if (p.samples) p.mean /= double(p.samples);
  if (lit) p.meanLit /= double(lit);
  p.litShare = p.samples ? double(lit) / double(p.samples) : 0.0;
  p.energy = p.light > 0 ? p.difference / p.light : (p.difference > 0 ? 1.0 : 0.0);
  return p;
}

CompressionError mergeCompressionErrors(const std::vector<CompressionError>& parts) {
  CompressionError r;
  double lit = 0;
  for (const CompressionError& p : parts) {
    r.mean += p.mean * double(p.samples);
    r.max = std::max(r.max, p.max);
    r.meanLit += p.meanLit * p.litShare * double(p.samples);
    lit += p.litShare * double(p.samples);
    r.difference += p.difference;
    r.light += p.light;
    r.samples += p.samples;
  }
  if (r.samples) r.mean /= double(r.samples);
  if (lit > 0) r.meanLit /= lit;
  r.litShare = r.samples ? lit / double(r.samples) : 0.0;
  r.energy = r.light > 0 ? r.difference / r.light : (r.difference > 0 ? 1.0 : 0.0);
  return r;
}

}  // namespace bounce::bake
