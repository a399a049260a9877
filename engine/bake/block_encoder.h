#pragma once
// One block's encoding for compressMatrix() (private to engine/bake): codes from the channel
// mean, then alternately the least-squares map of each channel (value_c = g (s_c u + o_c t),
// t = q/255, u = t^2; each block row weighted by 1 / its matrix row's magnitude squared, so the
// error is small relative to each receiver's light, not only to the block's largest entries)
// and the best code of each entry for that map. With a scale alone, colour that varies inside a
// block was the format's main error (about 5 % mean in the Cornell Box); a constant offset
// instead of o_c t gave zero entries a value and leaked light into shadowed patches (Sponza:
// 14 % mean error, up to 8x on unlit patches; with o_c t: 2.4 %).
#include <cstdint>
#include <vector>

namespace bounce::bake::detail {

class BlockEncoder {
 public:
  BlockEncoder(uint32_t b, float globalScale) : b_(b), g_(globalScale), q_(b * b) {}

  // v: the block's entries (3 channels, B*B each, row-major, zero padded, >= 0); weight: one
  // per block row. Writes BOUNCE_BLOCK_WORDS(B) words; false if the block is (numerically) zero.
  bool encode(const float* v, const double* weight, uint32_t* words);

 private:
  bool chooseChroma(const float* v);
  bool encodeWith(const float* v, const double* weight, bool useChroma, uint32_t* words, double& error);
  void fitMap(const float* v, const double* weight, float* scale, float* offset);
  void fitCodes(const float* v, const float* scale, const float* offset);
  void writeWords(const float* scale, const float* offset, uint32_t* words) const;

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

}  // namespace bounce::bake::detail
