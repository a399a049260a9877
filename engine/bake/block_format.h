#pragma once
// The block-compressed transport matrix as the bake file stores it and the GPU reads it. The
// words of a block are defined once, in shaders/shared.h (BOUNCE_BLOCK_*, which the shaders
// share); docs/bake-format.md describes the format. compression.h makes and multiplies such
// matrices; this header holds what reads or writes their words.
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shaders/shared.h"

namespace bounce::bake {

static_assert(BOUNCE_BLOCK_WORDS(8u) == 3u + 16u + 2u && BOUNCE_BLOCK_WORDS(16u) == 3u + 64u + 4u);
static_assert(BOUNCE_GPU_BLOCK_WORDS(8u) == 4u + 16u + 4u && BOUNCE_GPU_BLOCK_WORDS(16u) == 4u + 64u + 4u);
static_assert(BOUNCE_GPU_BLOCK_WORDS(8u) % 4u == 0 && BOUNCE_GPU_BLOCK_WORDS(16u) % 4u == 0, "whole uvec4s");
static_assert(BOUNCE_BLOCK_CHROMA_WORDS(16u) <= BOUNCE_GPU_BLOCK_CHROMA_WORDS, "the chroma bytes fit one uvec4");

// Chroma multiplier of a block row (shaders/shared.h): the nibble as a signed n in -8..7 gives
// 1 + n / 16 (0.5 .. 1.4375), exact in float, so the shaders compute the same floats
// (shaders/gi_chroma.glsl). Steps of 2^(1/14), tried first, gave the same errors (the scene's
// light, Cornell 1.1k / 4.2k, Sponza 5k: 0.64 / 0.40 / 0.80 %; these steps 0.64 / 0.40 / 0.82 %)
// but cost the lavapipe gather an exp2 per row.
constexpr float chromaMultiplier(uint32_t nibble) {
  return 1.0f + float(int(nibble & 15u) - ((nibble & 15u) >= 8u ? 16 : 0)) / 16.0f;
}
// The words of one block in the GPU layout the gather reads (shaders/shared.h,
// BOUNCE_GPU_BLOCK_WORDS; gpuBlockWords() lays a matrix out so).
constexpr uint32_t gpuWordsPerBlock(uint32_t blockSize) { return BOUNCE_GPU_BLOCK_WORDS(blockSize); }

struct CompressedMatrix {
  uint32_t n = 0;          // patches
  bool firstBounceSeparate = false;  // the blocks encode T - F (compression.h: FirstBounce)
  uint32_t blockSize = 16; // B
  uint32_t blockRows = 0;  // ceil(n / B), also the block columns
  float globalScale = 1;
  // Block row r holds blocks blockRowStart[r] .. blockRowStart[r+1]-1, each with its block column.
  std::vector<uint32_t> blockRowStart;  // blockRows + 1
  std::vector<uint32_t> blockColumn;    // one per stored block
  std::vector<uint32_t> blockData;      // wordsPerBlock() per stored block
  // One colour factor per receiver row and per sender column (the part of the matrix's colour
  // that follows its receiver or its sender).
  std::vector<float> rowColour;         // 4 per patch (rgb, 0)
  std::vector<float> columnColour;      // 4 per patch (rgb, 0)

  uint32_t wordsPerBlock() const { return BOUNCE_BLOCK_WORDS(blockSize); }
  uint32_t chromaWord() const { return BOUNCE_BLOCK_CHROMA_WORD(blockSize); }  // a block's first chroma word
  uint64_t blockCount() const { return blockColumn.size(); }
  const uint32_t* blockWords(uint64_t block) const { return blockData.data() + block * wordsPerBlock(); }
  uint64_t bytes() const {
    return 4 * (uint64_t(blockRowStart.size()) + blockColumn.size() + blockData.size() + rowColour.size() +
                columnColour.size());
  }
};

// A block's map (its header words): entry value scale_c t^2 + offset_c t before the factors.
struct BlockMap {
  glm::vec3 scale{0}, offset{0};
};
// The header of the block at `words` (exact: halves to floats).
BlockMap decodeBlockMap(const uint32_t* words);
// Writes the header words of `map`, each value rounded to half as GLSL's packHalf2x16 does in
// glm (to nearest, ties away from zero; compressMatrix() writes values that are halves already).
void encodeBlockMap(const BlockMap& map, uint32_t* words);
// Code `entry` (row-major, 0..B*B-1) of the block at `words`.
inline uint32_t blockCode(const uint32_t* words, uint32_t entry) {
  return (words[BOUNCE_BLOCK_CODE_WORD + entry / 4] >> (8 * (entry % 4))) & 0xffu;
}
// The chroma (r, 1, b) of row `row` (0..B-1) of the block at `words`.
glm::vec3 blockRowChroma(const uint32_t* words, uint32_t blockSize, uint32_t row);

// The problem with a matrix's tables ("" if none): a block size of 8 or 16, ceil(n / B) block
// rows, a finite global scale > 0, block row starts from 0 to the block count in order, block
// columns in range, wordsPerBlock() words per block with finite scales and offsets, and finite
// non-negative colour factors for n patches. Whatever reads the blocks may rely on all of it.
std::string validate(const CompressedMatrix& m);

// The blocks in the GPU layout (shaders/shared.h: BOUNCE_GPU_BLOCK_WORDS words per block, each
// on 16 bytes): per block its header and a zero, its codes, its chroma words zero padded to 4.
std::vector<uint32_t> gpuBlockWords(const CompressedMatrix& m);

}  // namespace bounce::bake
