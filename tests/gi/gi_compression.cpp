// Block compression of transport matrices: the documented format bit for bit (a hand-built
// block, the words of an encoded one), chroma bytes, empty blocks skipped, the size ratio, the
// products, and bad arguments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

#include "engine/bake/compression.h"
#include "engine/bake/reference.h"
#include "engine/bake/transport.h"
#include "engine/error.h"
#include "tests/gi/compression_test.h"

using namespace bounce;
using namespace bounce::bake;

TEST(Compression, Names) {
  for (Compression c : {Compression::None, Compression::Block8, Compression::Block16})
    EXPECT_EQ(parseCompression(compressionName(c)), c);
  EXPECT_EQ(compressionName(Compression::Block8), "block8");
  try {
    parseCompression("block32");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'block32'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseCompression(""), Error);
}

TEST(Compression, HandBuiltBlocksDecodeAsDocumented) {
  // 20 patches in blocks of 8: 3 block rows, the last padded. Two blocks: (0, 2) and (2, 1).
  CompressedMatrix m;
  m.n = 20;
  m.blockSize = 8;
  m.blockRows = 3;
  m.globalScale = 0.25f;
  m.blockRowStart = {0, 1, 1, 2};
  m.blockColumn = {2, 1};
  // Scales (r, g, b) and offsets (r, g, b) per block, as halves.
  const uint16_t h[2][6] = {{0x3C00, 0x3800, 0x4000, 0x2E66, 0x0000, 0xAE66},   // 1, 0.5, 2 | 0.1, 0, -0.1
                            {0x4200, 0x3400, 0x3555, 0x0000, 0x3400, 0x3C00}};  // 3, 0.25, 0.333 | 0, 0.25, 1
  auto codeOf = [](uint32_t block, uint32_t i, uint32_t j) {
    return uint8_t((block * 97 + i * 8 + j * 3 + 1) & 0xff);
  };
  // Chroma byte of block row i: r index in the low nibble, b in the high one (signed 4 bits).
  auto chromaOf = [](uint32_t block, uint32_t i) {
    return uint8_t(((i + 5 * block) & 15) | ((13 * i + block) & 15) << 4);
  };
  // The documented multiplier of a nibble: 1 + n / 16 for the signed n.
  auto multiplier = [](uint32_t nibble) {
    const int n = nibble < 8 ? int(nibble) : int(nibble) - 16;
    return 1.0 + n / 16.0;
  };
  for (uint32_t block = 0; block < 2; ++block) {
    m.blockData.push_back(uint32_t(h[block][0]) | uint32_t(h[block][1]) << 16);
    m.blockData.push_back(uint32_t(h[block][2]) | uint32_t(h[block][3]) << 16);
    m.blockData.push_back(uint32_t(h[block][4]) | uint32_t(h[block][5]) << 16);
    for (uint32_t w = 0; w < 16; ++w) {
      uint32_t word = 0;
      for (uint32_t b = 0; b < 4; ++b) {
        const uint32_t e = 4 * w + b;  // row-major, least significant byte first
        word |= uint32_t(codeOf(block, e / 8, e % 8)) << (8 * b);
      }
      m.blockData.push_back(word);
    }
    for (uint32_t w = 0; w < 2; ++w)
      m.blockData.push_back(uint32_t(chromaOf(block, 4 * w)) | uint32_t(chromaOf(block, 4 * w + 1)) << 8 |
                            uint32_t(chromaOf(block, 4 * w + 2)) << 16 | uint32_t(chromaOf(block, 4 * w + 3)) << 24);
  }
  for (uint32_t i = 0; i < 20; ++i)
    for (int c = 0; c < 4; ++c) {
      m.rowColour.push_back(c < 3 ? 1.0f + 0.1f * float(i % 3) + 0.2f * float(c) : 0.0f);
      m.columnColour.push_back(c < 3 ? 2.0f - 0.05f * float(i % 5) - 0.3f * float(c) : 0.0f);
    }
  ASSERT_EQ(m.blockData.size(), 2u * m.wordsPerBlock());
  EXPECT_EQ(m.bytes(), 4u * (4 + 2 + 42 + 2 * 80));

  const DenseRGB d = decompressMatrix(m);
  ASSERT_EQ(d.n, 20u);
  for (uint32_t i = 0; i < 20; ++i)
    for (uint32_t j = 0; j < 20; ++j)
      for (int c = 0; c < 3; ++c) {
        int block = -1;
        if (i < 8 && j >= 16) block = 0;
        if (i >= 16 && j >= 8 && j < 16) block = 1;
        double expected = 0, magnitude = 0;  // magnitude: of the terms, for float rounding
        if (block >= 0) {
          const double q = codeOf(block, i % 8, j % 8), f = m.rowColour[i * 4 + c] * m.columnColour[j * 4 + c] * 0.25;
          const double su = halfToFloatReference(h[block][c]) * (q / 255) * (q / 255),
                       o = halfToFloatReference(h[block][3 + c]) * (q / 255);
          const uint8_t chroma = chromaOf(block, i % 8);
          const double k = c == 0 ? multiplier(chroma & 15u) : c == 2 ? multiplier(chroma >> 4) : 1.0;
          expected = f * (su + o) * k;
          magnitude = f * (std::abs(su) + std::abs(o)) * k;
        }
        ASSERT_NEAR(d.at(c, i, j), expected, 1e-6 * magnitude + 1e-12) << i << ", " << j << ", channel " << c;
      }
  // multiply() reads the same format.
  const std::vector<glm::vec3> x = randomVector(20, 1);
  const std::vector<glm::dvec3> y = multiply(m, x), yd = multiply(d, x);
  for (uint32_t i = 0; i < 20; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(y[i][c], yd[i][c], 1e-6 * std::abs(yd[i][c]) + 1e-12);
}

// Colour that follows the receiver inside one block column (each row of each block its own
// tint, up to +-30 % in r and b, which no row and column factor can hold): the chroma bytes
// carry it, so each row's decoded light from each block keeps its colour to the multipliers'
// rounding (steps of 1/16, up to 3 % off) and the map's fit, where a block's map alone would miss by
// up to 30 %.
TEST(Compression, ChromaBytesFollowTheReceiversColour) {
  const uint32_t n = 64, B = 16;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> magnitude(0.1f, 1.0f), tint(-0.3f, 0.3f);
  DenseRGB m = zeroMatrix(n);
  std::vector<glm::vec3> colour(size_t(n) * (n / B));
  for (glm::vec3& c : colour) c = glm::vec3(1.0f + tint(rng), 1.0f, 1.0f + tint(rng));
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) set(m, i, j, magnitude(rng) * 1e-3f * colour[size_t(i) * (n / B) + j / B]);
  const CompressedMatrix c = compressMatrix(m, B, 2);
  ASSERT_EQ(c.blockCount(), uint64_t(n / B) * (n / B));
  const DenseRGB d = decompressMatrix(c);
  uint32_t tinted = 0;
  double worst = 0;
  for (uint32_t k = 0; k < c.blockCount(); ++k)
    for (uint32_t i = 0; i < B; ++i) {
      const glm::vec3 chroma = blockRowChroma(&c.blockData[k * c.wordsPerBlock()], B, i);
      tinted += chroma != glm::vec3(1.0f);
    }
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t bc = 0; bc < n / B; ++bc) {
      glm::dvec3 exact(0), decoded(0);
      for (uint32_t j = bc * B; j < (bc + 1) * B; ++j)
        for (int ch = 0; ch < 3; ++ch) exact[ch] += m.at(ch, i, j), decoded[ch] += d.at(ch, i, j);
      for (int ch : {0, 2}) worst = std::max(worst, std::abs((decoded[ch] / decoded.y) / (exact[ch] / exact.y) - 1));
    }
  std::printf("rows with a chroma byte %u of %llu, worst colour ratio error %.2f %%\n", tinted,
              (unsigned long long)(c.blockCount() * B), 100 * worst);
  EXPECT_GT(tinted, c.blockCount() * B / 2);
  EXPECT_LT(worst, 0.06);  // measured 4.0 %: half a step and the map's fit
  // A matrix whose colour the factors hold (one colour, 2 % noise) keeps neutral bytes.
  const CompressedMatrix plain = compressMatrix(randomDense(n, 3), B, 2);
  uint32_t plainTinted = 0;
  for (uint32_t k = 0; k < plain.blockCount(); ++k)
    for (uint32_t i = 0; i < B; ++i)
      plainTinted += blockRowChroma(&plain.blockData[k * plain.wordsPerBlock()], B, i) != glm::vec3(1.0f);
  EXPECT_EQ(plainTinted, 0u);
}

TEST(Compression, EncodedWordsFollowTheFormat) {
  // One entry (1, 5) of colour (2, 1, 0.5) * 0.01 in a 16 x 16 matrix, blocks of 8, and a grey
  // entry (9, 10).
  DenseRGB m = zeroMatrix(16);
  set(m, 1, 5, glm::vec3(2.0f, 1.0f, 0.5f) * 0.01f);
  set(m, 9, 10, glm::vec3(0.01f));  // block (1, 1): grey
  const CompressedMatrix c = compressMatrix(m, 8, 1);
  ASSERT_EQ(c.blockCount(), 2u);
  EXPECT_EQ(c.blockRowStart, (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(c.blockColumn, (std::vector<uint32_t>{0, 1}));
  ASSERT_EQ(c.rowColour.size(), 64u);
  ASSERT_EQ(c.columnColour.size(), 64u);
  const uint32_t* b0 = c.blockData.data();
  // The entry is the block's largest: code 255 at byte 1 of word 3 + (1 * 8 + 5) / 4 = 6.
  for (uint32_t w = 3; w < 19; ++w) EXPECT_EQ(b0[w], w == 6 ? 0xFFu << 8 : 0u) << "word " << w;
  const uint32_t* b1 = b0 + c.wordsPerBlock();  // entry (1, 2) of block (1, 1): word 3 + 10/4, byte 2
  for (uint32_t w = 3; w < 19; ++w) EXPECT_EQ(b1[w], w == 5 ? 0xFFu << 16 : 0u) << "word " << w;
  // Decoded, both entries come back (scales, offsets and colour factors together).
  const DenseRGB d = decompressMatrix(c);
  EXPECT_NEAR(d.at(0, 1, 5), 0.02f, 0.02f * 1e-3f);
  EXPECT_NEAR(d.at(1, 1, 5), 0.01f, 0.01f * 1e-3f);
  EXPECT_NEAR(d.at(2, 1, 5), 0.005f, 0.005f * 1e-3f);
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(d.at(ch, 9, 10), 0.01f, 0.01f * 1e-3f);
  EXPECT_EQ(d.at(0, 1, 4), 0.0f);  // a zero entry next to it stays exactly zero
}

TEST(Compression, SkipsEmptyBlocks) {
  DenseRGB m = zeroMatrix(64);  // 4 x 4 blocks of 16
  set(m, 0, 0, glm::vec3(1.0f));
  set(m, 20, 60, glm::vec3(0.5f, 0.0f, 0.0f));
  set(m, 63, 63, glm::vec3(0.0f, 0.0f, 1e-3f));
  set(m, 40, 10, glm::vec3(-1e-9f));  // a rounding residue: zero, its block skipped
  const CompressedMatrix c = compressMatrix(m, 16, 2);
  EXPECT_EQ(c.blockCount(), 3u);
  EXPECT_EQ(c.blockRowStart, (std::vector<uint32_t>{0, 1, 2, 2, 3}));
  EXPECT_EQ(c.blockColumn, (std::vector<uint32_t>{0, 3, 3}));
  EXPECT_EQ(c.bytes(), 4u * (5 + 3 + 3 * 71 + 2 * 4 * 64));
  const DenseRGB d = decompressMatrix(c);
  EXPECT_NEAR(d.at(0, 20, 60), 0.5f, 1e-3f);
  EXPECT_EQ(d.at(1, 20, 60), 0.0f);
  EXPECT_NEAR(d.at(2, 63, 63), 1e-3f, 1e-6f);
  EXPECT_EQ(d.at(0, 40, 10), 0.0f);

  const CompressedMatrix empty = compressMatrix(zeroMatrix(40), 8, 2);
  EXPECT_EQ(empty.blockCount(), 0u);
  EXPECT_EQ(empty.blockRowStart, std::vector<uint32_t>(6, 0));
  const DenseRGB zero = decompressMatrix(empty);
  EXPECT_EQ(zero.channel[1], std::vector<float>(1600, 0.0f));
}

TEST(Compression, DenseMatrixIsTenTimesSmaller) {
  const uint32_t n = 512;
  const DenseRGB m = randomDense(n, 3);
  for (uint32_t b : {8u, 16u}) {
    const CompressedMatrix c = compressMatrix(m, b, 2);
    EXPECT_EQ(c.blockCount(), uint64_t(n / b) * (n / b));
    const double ratio = double(m.bytes()) / double(c.bytes());
    // block16: 71 words + a column per 256 entries (10.8x, less the colour factors' 32 bytes per
    // patch: 10.1x at 512 patches); block8: 21 words + a column per 64 (8.3x).
    EXPECT_GE(ratio, b == 16 ? 10.0 : 8.2) << "block" << b;
    // Entry errors: the 8-bit codes and the colour noise the per-block scales cannot follow.
    const DenseRGB d = decompressMatrix(c);
    double sumError = 0, sum = 0;
    for (int ch = 0; ch < 3; ++ch)
      for (size_t k = 0; k < m.channel[ch].size(); ++k) {
        sumError += std::abs(d.channel[ch][k] - m.channel[ch][k]);
        sum += m.channel[ch][k];
      }
    EXPECT_LT(sumError / sum, 0.02) << "block" << b;
    const CompressionError e = measureCompressionError(c, m, {randomVector(n, 4)});
    EXPECT_LT(e.mean, 0.002) << "block" << b;  // random entry errors average out in M x
    std::printf("dense 512 x 512, block%u: %.2fx smaller, entries %.3f %% off, M x mean %.4f %%\n", b, ratio,
                100 * sumError / sum, 100 * e.mean);
  }
}

TEST(Compression, MultiplyEqualsDecompressThenMultiply) {
  const Box box = closedBox(6, true);
  const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2)[0];
  const std::vector<glm::vec3> x = randomVector(T.n, 5);
  for (uint32_t b : {8u, 16u}) {
    const CompressedMatrix c = compressMatrix(T, b, 2);
    const std::vector<glm::dvec3> y = multiply(c, x), yd = multiply(decompressMatrix(c), x);
    for (uint32_t i = 0; i < T.n; ++i)
      for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(y[i][ch], yd[i][ch], 1e-6 * yd[i][ch]);
    // Same result whatever the thread count.
    const CompressedMatrix c1 = compressMatrix(T, b, 1);
    EXPECT_EQ(c1.blockData, c.blockData);
    EXPECT_EQ(c1.globalScale, c.globalScale);
  }
}

TEST(Compression, BadArgumentsThrow) {
  const DenseRGB m = randomDense(20, 1);
  for (uint32_t b : {0u, 4u, 12u, 32u}) EXPECT_THROW(compressMatrix(m, b), Error) << b;
  DenseRGB broken = m;
  broken.channel[2].resize(10);
  EXPECT_THROW(compressMatrix(broken, 8), Error);
  DenseRGB nan = m;
  nan.channel[0][7] = NAN;
  EXPECT_THROW(compressMatrix(nan, 8), Error);
  DenseRGB negative = m;
  negative.channel[1][3] = -0.5f;
  EXPECT_THROW(compressMatrix(negative, 8), Error);

  const CompressedMatrix good = compressMatrix(m, 8, 1);
  auto expectBroken = [&](auto change) {
    CompressedMatrix c = good;
    change(c);
    EXPECT_THROW(decompressMatrix(c), Error);
    EXPECT_THROW(multiply(c, randomVector(20, 2)), Error);
  };
  expectBroken([](CompressedMatrix& c) { c.blockSize = 4; });
  expectBroken([](CompressedMatrix& c) { c.blockRows = 2; });
  expectBroken([](CompressedMatrix& c) { c.blockRowStart.pop_back(); });
  expectBroken([](CompressedMatrix& c) { c.blockColumn[1] = 3; });
  expectBroken([](CompressedMatrix& c) { c.blockData.pop_back(); });
  expectBroken([](CompressedMatrix& c) { c.globalScale = NAN; });
  expectBroken([](CompressedMatrix& c) { std::swap(c.blockRowStart[1], c.blockRowStart[2]); });
  EXPECT_THROW(multiply(good, randomVector(19, 2)), Error);
}

