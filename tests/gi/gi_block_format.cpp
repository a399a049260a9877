// The one definition of the block format (shaders/shared.h, engine/bake/block_format.h): the
// layout constants, the header's halves, validate(), and the GPU layout of the blocks against
// the stored one word by word.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <glm/gtc/packing.hpp>

#include "engine/bake/block_format.h"
#include "engine/bake/compression.h"
#include "engine/bake/temporal.h"
#include "engine/error.h"
#include "tests/gi/compression_test.h"

using namespace bounce;
using namespace bounce::bake;

namespace {

// The matrices the tests read: a compressed one (the encoder's words, chroma bytes included)
// and synthetic ones of both block sizes with an empty block row.
std::vector<CompressedMatrix> sampleMatrices() {
  DenseRGB tinted = randomDense(40, 5);
  for (uint32_t i = 0; i < 40; ++i)
    for (uint32_t j = 0; j < 40; ++j) tinted.channel[0][size_t(i) * 40 + j] *= 1.0f + 0.3f * float(i % 3);
  return {compressMatrix(tinted, 8, 1), compressMatrix(randomDense(70, 6), 16, 1),
          syntheticBlockMatrix(100, 8, 1, 3, {}, 4), syntheticBlockMatrix(150, 16, 2, 4, {7}, 2)};
}

}  // namespace

TEST(BlockFormat, LayoutConstants) {
  EXPECT_EQ(BOUNCE_BLOCK_HEADER_WORDS, 3u);
  EXPECT_EQ(BOUNCE_GPU_BLOCK_HEADER_WORDS, 4u);
  EXPECT_EQ(BOUNCE_GPU_BLOCK_CHROMA_WORDS, 4u);
  for (uint32_t B : {8u, 16u}) {
    CompressedMatrix m;
    m.blockSize = B;
    EXPECT_EQ(BOUNCE_BLOCK_ROW_CODE_WORDS(B), B / 4) << B;
    EXPECT_EQ(BOUNCE_BLOCK_CODE_WORDS(B), B * B / 4) << B;
    EXPECT_EQ(BOUNCE_BLOCK_CHROMA_WORDS(B), B / 4) << B;
    // What compression.h's functions said before the constants existed.
    EXPECT_EQ(m.wordsPerBlock(), 3 + B * B / 4 + B / 4) << B;
    EXPECT_EQ(m.chromaWord(), 3 + B * B / 4) << B;
    EXPECT_EQ(gpuWordsPerBlock(B), 8 + B * B / 4) << B;
    EXPECT_EQ(BOUNCE_BLOCK_WORDS(B), m.wordsPerBlock()) << B;
    EXPECT_EQ(BOUNCE_GPU_BLOCK_WORDS(B), gpuWordsPerBlock(B)) << B;
    EXPECT_EQ(BOUNCE_GPU_BLOCK_CODE_WORD, 4u);
    EXPECT_EQ(BOUNCE_GPU_BLOCK_CHROMA_WORD(B), 4 + B * B / 4) << B;
  }
}

// Words 0..2 are packHalf2x16(scale.r, scale.g), (scale.b, offset.r), (offset.g, offset.b).
TEST(BlockFormat, HeaderHalvesInTheirDocumentedOrder) {
  const uint32_t words[3] = {0x38003c00u, 0x2e664000u, 0xae660000u};  // 1, 0.5 | 2, 0.1 | 0, -0.1
  const BlockMap map = decodeBlockMap(words);
  EXPECT_EQ(map.scale, glm::vec3(1.0f, 0.5f, 2.0f));
  EXPECT_EQ(map.offset, glm::vec3(halfToFloatReference(0x2e66), 0.0f, halfToFloatReference(0xae66)));
  uint32_t again[3] = {};
  encodeBlockMap(map, again);
  EXPECT_EQ(std::memcmp(words, again, sizeof words), 0);
}

// Every finite half, in every slot, comes back bit for bit: what compressMatrix() writes (values
// that are halves already) is stored exactly.
TEST(BlockFormat, EveryFiniteHalfRoundTrips) {
  for (uint32_t h = 0; h < 0x10000u; ++h) {
    if (((h >> 10) & 0x1f) == 0x1f) continue;  // infinities and NaNs
    const float v = glm::unpackHalf2x16(h).x;
    for (int slot = 0; slot < 6; ++slot) {
      BlockMap map;
      (slot < 3 ? map.scale : map.offset)[slot % 3] = v;
      uint32_t words[3] = {};
      encodeBlockMap(map, words);
      const uint32_t stored = (words[slot / 2] >> (16 * (slot % 2))) & 0xffffu;
      ASSERT_EQ(stored, h) << "half " << h << ", slot " << slot;
      const BlockMap back = decodeBlockMap(words);
      const float got = (slot < 3 ? back.scale : back.offset)[slot % 3];
      ASSERT_EQ(std::memcmp(&got, &v, sizeof v), 0) << "half " << h << ", slot " << slot;
    }
  }
}

TEST(BlockFormat, CodesAndChromaAtTheirWords) {
  const CompressedMatrix m = syntheticBlockMatrix(64, 16, 1, 9);
  for (uint64_t k = 0; k < m.blockCount(); ++k) {
    const uint32_t* words = m.blockWords(k);
    ASSERT_EQ(words, m.blockData.data() + k * m.wordsPerBlock());
    for (uint32_t e = 0; e < 256; ++e) ASSERT_EQ(blockCode(words, e), (words[3 + e / 4] >> (8 * (e % 4))) & 0xffu);
  }
  CompressedMatrix tinted = m;
  uint32_t* words = tinted.blockData.data();
  words[tinted.chromaWord() + 1] = 0x000000f1u;  // row 4: r nibble 1, b nibble -1
  EXPECT_EQ(blockRowChroma(words, 16, 4), glm::vec3(1.0625f, 1.0f, 0.9375f));
  EXPECT_EQ(blockRowChroma(words, 16, 5), glm::vec3(1.0f));
  EXPECT_EQ(chromaMultiplier(8), 0.5f);
  EXPECT_EQ(chromaMultiplier(7), 1.4375f);
}

TEST(BlockFormat, ValidateNamesTheProblem) {
  for (const CompressedMatrix& good : sampleMatrices()) EXPECT_EQ(validate(good), "");
  const CompressedMatrix good = syntheticBlockMatrix(100, 16, 1, 3);
  auto problem = [&](auto change) {
    CompressedMatrix m = good;
    change(m);
    return validate(m);
  };
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.blockSize = 4; }), "block size 4, expected 8 or 16");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.blockRows = 6; }), "6 block rows for 100 patches");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.globalScale = 0; }), "global scale 0");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.globalScale = NAN; }), "global scale nan");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.blockRowStart.pop_back(); }),
            "blockRowStart has 7 entries, expected 8");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.blockRowStart[0] = 1; }), "blockRowStart[0] is 1, not 0");
  EXPECT_EQ(problem([](CompressedMatrix& m) { std::swap(m.blockRowStart[1], m.blockRowStart[2]); }),
            "blockRowStart decreases at 2");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.blockRowStart.back() += 1; }),
            "blockRowStart ends at 20, the data has 19");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.blockColumn[3] = 7; }), "block 3 has column 7 of 7");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.blockData.pop_back(); }),
            "block data has 1348 words for 19 blocks of 71");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.blockData[71 * 5 + 2] = 0x7c00u << 16; }),
            "block 5 has a non-finite scale or offset");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.rowColour.resize(4 * 99); }),
            "colour factors for 99 rows and 100 columns, not 100");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.columnColour[6] = -1; }), "a colour factor is negative or not finite");
  EXPECT_EQ(problem([](CompressedMatrix& m) { m.rowColour[6] = INFINITY; }),
            "a colour factor is negative or not finite");
  CompressedMatrix bad = good;
  bad.blockData.pop_back();
  EXPECT_THROW(gpuBlockWords(bad), Error);
}

// The GPU layout word by word against the stored one, and against the repacking the gather's
// upload did before gpuBlockWords() existed.
TEST(BlockFormat, GpuLayoutHoldsTheStoredWords) {
  for (const CompressedMatrix& m : sampleMatrices()) {
    const uint32_t B = m.blockSize, W = m.wordsPerBlock(), G = gpuWordsPerBlock(B), codes = B * B / 4;
    const std::vector<uint32_t> gpu = gpuBlockWords(m);
    ASSERT_EQ(gpu.size(), m.blockCount() * G) << B;
    for (uint64_t k = 0; k < m.blockCount(); ++k) {
      const uint32_t* s = m.blockWords(k);
      const uint32_t* g = gpu.data() + k * G;
      for (uint32_t w = 0; w < 3; ++w) ASSERT_EQ(g[w], s[w]) << "block " << k << ", header word " << w;
      ASSERT_EQ(g[3], 0u) << "block " << k;
      for (uint32_t w = 0; w < codes; ++w) ASSERT_EQ(g[4 + w], s[3 + w]) << "block " << k << ", code word " << w;
      for (uint32_t w = 0; w < 4; ++w)
        ASSERT_EQ(g[4 + codes + w], w < B / 4 ? s[3 + codes + w] : 0u) << "block " << k << ", chroma word " << w;
      // Every row's chroma as the gather reads it (one uvec4 after the codes).
      for (uint32_t i = 0; i < B; ++i) {
        const uint32_t byte = (g[4 + codes + i / 4] >> (8 * (i % 4))) & 0xffu;
        ASSERT_EQ(glm::vec3(chromaMultiplier(byte), 1.0f, chromaMultiplier(byte >> 4)), blockRowChroma(s, B, i));
      }
    }
    std::vector<uint32_t> repacked(m.blockCount() * G, 0);
    for (size_t b = 0; b < m.blockCount(); ++b) {
      std::copy_n(m.blockData.begin() + b * W, 3, repacked.begin() + b * G);
      std::copy_n(m.blockData.begin() + b * W + 3, codes, repacked.begin() + b * G + 4);
      std::copy_n(m.blockData.begin() + b * W + m.chromaWord(), B / 4, repacked.begin() + b * G + 4 + codes);
    }
    EXPECT_EQ(gpu, repacked) << B;
  }
  EXPECT_TRUE(gpuBlockWords(compressMatrix(zeroMatrix(20), 8, 1)).empty());
}
