#include "engine/bake/block_encoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <glm/gtc/packing.hpp>

#include "engine/bake/block_format.h"

namespace bounce::bake::detail {
namespace {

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

constexpr float kHalfMax = 65504.0f;
constexpr float kHalfMinNormal = 6.103515625e-05f;  // 2^-14
// The floor of the entry weights, relative to the block's largest entry (measured: 0.01 gave
// the lowest mean error on Sponza and the Cornell Box, 1.7 % -> 1.2 % and 2.1 % -> 1.7 %).
constexpr double kEntryFloor = 0.01;

// x as the half the map stores: clamped to the half range, rounded to nearest even, and no half
// subnormals (they become 0), so that encodeBlockMap() stores it exactly.
float toHalfRange(double x) {
  float f = float(std::clamp(x, double(-kHalfMax), double(kHalfMax)));
  if (std::abs(f) < kHalfMinNormal) f = 0;  // no half subnormals reach the GPU
  return glm::unpackHalf2x16(floatToHalf(f)).x;
}

// The signed index n (-8..7) whose chromaMultiplier is nearest to ratio in log.
int nearestChroma(double ratio) {
  int best = 0;
  double bestError = 1e300;
  for (int n = -8; n <= 7; ++n)
    if (const double e = std::abs(std::log(ratio / chromaMultiplier(uint32_t(n)))); e < bestError)
      bestError = e, best = n;
  return best;
}

}  // namespace

bool BlockEncoder::encode(const float* v, const double* weight, uint32_t* words) {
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
  candidate_.resize(BOUNCE_BLOCK_WORDS(b_));
  const bool okChroma = encodeWith(v, weight, true, candidate_.data(), chroma);
  if (okChroma && (!okNeutral || chroma < neutral)) {
    std::copy(candidate_.begin(), candidate_.end(), words);
    return true;
  }
  return okNeutral;
}

// Each block row's chroma (its entries' summed colour, r and b against g, over the whole
// block's, which the map carries: the nearest chromaMultiplier) into tint_; whether any
// row's is not neutral.
bool BlockEncoder::chooseChroma(const float* v) {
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

// One candidate encoding, with tint_'s chroma bytes (useChroma) or neutral ones; error: sum over
// entries of the fit's weight times the squared difference of the decoded entry (chroma
// included) from v, over the channels.
bool BlockEncoder::encodeWith(const float* v, const double* weight, bool useChroma, uint32_t* words, double& error) {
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
  writeWords(scale, offset, words);
  return true;
}

// The block's words (shaders/shared.h): its map, q_'s codes and chroma_'s bytes.
void BlockEncoder::writeWords(const float* scale, const float* offset, uint32_t* words) const {
  encodeBlockMap({glm::vec3(scale[0], scale[1], scale[2]), glm::vec3(offset[0], offset[1], offset[2])}, words);
  for (uint32_t w = 0; w < BOUNCE_BLOCK_CODE_WORDS(b_); ++w)
    words[BOUNCE_BLOCK_CODE_WORD + w] = uint32_t(q_[4 * w]) | uint32_t(q_[4 * w + 1]) << 8 |
                                        uint32_t(q_[4 * w + 2]) << 16 | uint32_t(q_[4 * w + 3]) << 24;
  for (uint32_t w = 0; w < BOUNCE_BLOCK_CHROMA_WORDS(b_); ++w)
    words[BOUNCE_BLOCK_CHROMA_WORD(b_) + w] = uint32_t(chroma_[4 * w]) | uint32_t(chroma_[4 * w + 1]) << 8 |
                                              uint32_t(chroma_[4 * w + 2]) << 16 | uint32_t(chroma_[4 * w + 3]) << 24;
}

// Weighted least squares per channel of v_c ~ g (s_c u + o_c): the 2 x 2 normal equations,
// solved for s and o (or s alone with o = 0 when the codes do not vary), rounded to half.
void BlockEncoder::fitMap(const float* v, const double* weight, float* scale, float* offset) {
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
void BlockEncoder::fitCodes(const float* v, const float* scale, const float* offset) {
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

}  // namespace bounce::bake::detail
