// Block compression of transport matrices: the documented format bit for bit (a hand-built
// block, the words of an encoded one), empty blocks skipped, the size ratio, and the error of
// the compressed indirect light on the transport matrix of a synthetic closed box.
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

using namespace bounce;
using namespace bounce::bake;

namespace {

DenseRGB zeroMatrix(uint32_t n) {
  DenseRGB m;
  m.n = n;
  for (auto& c : m.channel) c.assign(size_t(n) * n, 0.0f);
  return m;
}

void set(DenseRGB& m, uint32_t i, uint32_t j, glm::vec3 v) {
  for (int c = 0; c < 3; ++c) m.channel[c][size_t(i) * m.n + j] = v[c];
}

// Entries of random magnitude (a factor of 10) with one colour and a 2 % colour noise.
DenseRGB randomDense(uint32_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> magnitude(0.1f, 1.0f), noise(-0.02f, 0.02f);
  DenseRGB m = zeroMatrix(n);
  const glm::vec3 colour(1.0f, 0.8f, 0.6f);
  for (size_t k = 0; k < size_t(n) * n; ++k) {
    const float v = magnitude(rng) * 1e-3f;
    for (int c = 0; c < 3; ++c) m.channel[c][k] = v * colour[c] * (1.0f + noise(rng));
  }
  return m;
}

std::vector<glm::vec3> randomVector(uint32_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec3> v(n);
  for (auto& x : v) x = glm::vec3(u(rng), u(rng), u(rng));
  return v;
}

float halfToFloatReference(uint16_t h) {  // zero and normal halves only, which is all the tests use
  if ((h & 0x7fff) == 0) return 0.0f;
  const float magnitude = std::ldexp(1.0f + float(h & 0x3ff) / 1024.0f, int((h >> 10) & 0x1f) - 15);
  return (h & 0x8000) ? -magnitude : magnitude;
}

// The transport matrix of a closed box: g x g patches on each inward face of the unit cube,
// Morton order of the centres (like buildPatches), point-to-disk form factors (no singularity
// at the edges) normalised to rows of 1, and albedos with a texture-like variation:
// `saturated` gives Cornell-box walls (red left, green right), otherwise mild colours like
// Sponza's averaged textures.
struct Box {
  SparseMatrix F;
  std::vector<glm::vec3> albedo;
  std::vector<glm::dvec3> centre, normal;
};

Box closedBox(int g, bool saturated) {
  struct Patch {
    glm::dvec3 centre, normal;
    int face;
    double u, v;
    uint64_t morton;
  };
  auto spread = [](uint64_t x) {
    uint64_t r = 0;
    for (int b = 0; b < 10; ++b) r |= ((x >> b) & 1u) << (3 * b);
    return r;
  };
  std::vector<Patch> patches;
  for (int face = 0; face < 6; ++face) {
    const int axis = face / 2;
    const double side = face % 2;
    for (int a = 0; a < g; ++a)
      for (int b = 0; b < g; ++b) {
        Patch p{};
        p.u = (a + 0.5) / g;
        p.v = (b + 0.5) / g;
        p.centre[axis] = side;
        p.centre[(axis + 1) % 3] = p.u;
        p.centre[(axis + 2) % 3] = p.v;
        p.normal[axis] = side > 0 ? -1.0 : 1.0;
        p.face = face;
        const glm::u64vec3 q(p.centre * 1023.0);
        p.morton = spread(q.x) | spread(q.y) << 1 | spread(q.z) << 2;
        patches.push_back(p);
      }
  }
  std::stable_sort(patches.begin(), patches.end(),
                   [](const Patch& a, const Patch& b) { return a.morton < b.morton; });
  Box box;
  const size_t n = patches.size();
  const double area = 1.0 / (double(g) * g);
  for (const Patch& p : patches) {
    box.centre.push_back(p.centre);
    box.normal.push_back(p.normal);
    glm::vec3 base = saturated ? glm::vec3(0.725f, 0.71f, 0.68f) : glm::vec3(0.65f, 0.6f, 0.55f);
    if (p.face == 0) base = saturated ? glm::vec3(0.63f, 0.065f, 0.05f) : glm::vec3(0.6f, 0.5f, 0.4f);
    if (p.face == 1) base = saturated ? glm::vec3(0.14f, 0.45f, 0.09f) : glm::vec3(0.45f, 0.5f, 0.6f);
    box.albedo.push_back(base * float(0.8 + 0.2 * std::sin(17.0 * p.u) * std::cos(11.0 * p.v)));
  }
  box.F.rows = box.F.cols = uint32_t(n);
  box.F.rowStart.push_back(0);
  std::vector<double> row(n);
  for (size_t i = 0; i < n; ++i) {
    double sum = 0;
    for (size_t j = 0; j < n; ++j) {
      row[j] = 0;
      const glm::dvec3 d = patches[j].centre - patches[i].centre;
      const double r2 = glm::dot(d, d);
      const double ci = glm::dot(patches[i].normal, d), cj = -glm::dot(patches[j].normal, d);
      if (patches[i].face == patches[j].face || ci <= 0 || cj <= 0) continue;
      sum += row[j] = ci * cj / r2 * area / (M_PI * r2 + area);
    }
    for (size_t j = 0; j < n; ++j)
      if (row[j] > 0) {
        box.F.column.push_back(uint32_t(j));
        box.F.value.push_back(float(row[j] / sum));
      }
    box.F.rowStart.push_back(box.F.value.size());
  }
  return box;
}

// Primary radiosity from a point light under the ceiling: albedo * cos / r^2.
std::vector<glm::vec3> lightInput(const Box& box) {
  std::vector<glm::vec3> B0(box.centre.size());
  for (size_t i = 0; i < B0.size(); ++i) {
    const glm::dvec3 d = glm::dvec3(0.5, 0.95, 0.5) - box.centre[i];
    const double r2 = glm::dot(d, d);
    B0[i] = box.albedo[i] * float(std::max(glm::dot(box.normal[i], d), 0.0) / (r2 * std::sqrt(r2)));
  }
  return B0;
}

}  // namespace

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
  auto chromaOf = [](uint32_t block, uint32_t i) { return uint8_t(((i + 5 * block) & 15) | ((13 * i + block) & 15) << 4); };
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
    for (uint32_t i = 0; i < B; ++i) plainTinted += blockRowChroma(&plain.blockData[k * plain.wordsPerBlock()], B, i) != glm::vec3(1.0f);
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

TEST(Compression, IndirectLightErrorOnClosedBox) {
  // The bound of the format: codes carry the entry, the per-block maps (t^2 and t terms) and
  // the row and column colour factors and each block row's chroma its colour. Measured at 864
  // patches (block8 / block16), mean / max: mild colours 0.03 / 0.27 % and 0.03 / 0.28 % for
  // random B0, 0.13 / 0.61 % and 0.17 / 0.83 % for a point light; saturated Cornell walls
  // 0.07 / 0.62 % and 0.08 / 0.61 % (random), 0.37 / 1.9 % and 0.46 / 2.6 % (point light); the
  // chroma bytes cost these well-factored boxes 0.03-0.06 points for the point light and win
  // 0.25-0.6 points where colour follows the receiver (Cornell Box, Sponza). Bounds: mean <
  // 0.5 % and max < 2 % (mild), mean < 1 % and max < 5 % (saturated).
  struct Bound {
    bool saturated;
    double mean, max;
  };
  for (const Bound& bound : {Bound{false, 0.005, 0.02}, Bound{true, 0.01, 0.05}}) {
    const Box box = closedBox(12, bound.saturated);
    const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2)[0];
    for (uint32_t b : {8u, 16u}) {
      const CompressedMatrix c = compressMatrix(T, b, 2);
      // block16 (the default) at least 10x smaller; block8 (3 + 16 + 2 words per 64 entries and a
      // block column, plus 32 bytes of colour factors per patch) about 8.5x at this size.
      EXPECT_GE(double(T.bytes()) / double(c.bytes()), b == 16 ? 10.0 : 8.3);
      for (int input = 0; input < 2; ++input) {
        const CompressionError e =
            measureCompressionError(c, T, {input ? lightInput(box) : randomVector(T.n, 6)});
        const char* name = input ? "point light" : "random";
        std::printf("box %u patches, %s, block%u, %s B0: mean %.3f %%, max %.3f %%\n", T.n,
                    bound.saturated ? "saturated" : "mild", b, name, 100 * e.mean, 100 * e.max);
        EXPECT_LT(e.mean, bound.mean) << name << ", block" << b;
        EXPECT_LT(e.max, bound.max) << name << ", block" << b;
        EXPECT_GT(e.mean, 0.0);
      }
    }
  }
}

TEST(Compression, EveryRowSumIsExact) {
  // Each row's colour factor is fitted last so that the decoded row sums are the exact ones,
  // per channel: a uniform input (a furnace) is exact, whatever the blocks' quantisation, and
  // with dropped blocks too.
  const Box box = closedBox(8, true);
  const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2)[0];
  const std::vector<glm::vec3> ones(T.n, glm::vec3(1.0f));
  const std::vector<glm::dvec3> exact = multiply(T, ones);
  for (uint32_t b : {8u, 16u})
    for (double budget : {0.0, 0.01}) {
      const CompressedMatrix c = compressMatrix(T, b, 2, budget);
      const std::vector<glm::dvec3> y = multiply(c, ones);
      for (uint32_t i = 0; i < T.n; ++i)
        for (int ch = 0; ch < 3; ++ch)
          ASSERT_NEAR(y[i][ch], exact[i][ch], 2e-6 * exact[i][ch]) << "block" << b << " budget " << budget << " row " << i;
    }
}

TEST(Compression, DropBudgetBoundsTheDroppedLight) {
  // A matrix whose light falls off away from the diagonal: far blocks carry little of a row's
  // light, so a budget drops them; no row's dropped blocks carry more than the budget of its
  // light, and for any input a row's error stays within budget x row sum x largest input (plus
  // the quantisation's).
  const uint32_t n = 160;
  DenseRGB m = zeroMatrix(n);
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) {
      const float d = float(i > j ? i - j : j - i);
      set(m, i, j, glm::vec3(1.0f, 0.8f, 0.6f) * (std::exp(-d / 6.0f) + 1e-4f));
    }
  const std::vector<glm::vec3> ones(n, glm::vec3(1.0f));
  const std::vector<glm::dvec3> rowSum = multiply(m, ones);
  const CompressedMatrix all = compressMatrix(m, 16, 2, 0.0);
  EXPECT_EQ(all.blockCount(), uint64_t(all.blockRows) * all.blockRows);  // budget 0 keeps every block
  for (double budget : {0.001, 0.01, kMaxDropBudget}) {
    const CompressedMatrix c = compressMatrix(m, 16, 2, budget);
    EXPECT_LT(c.blockCount(), all.blockCount()) << budget;
    std::vector<char> stored(size_t(c.blockRows) * c.blockRows, 0);
    for (uint32_t br = 0; br < c.blockRows; ++br)
      for (uint32_t k = c.blockRowStart[br]; k < c.blockRowStart[br + 1]; ++k)
        stored[size_t(br) * c.blockRows + c.blockColumn[k]] = 1;
    for (uint32_t i = 0; i < n; ++i) {
      double dropped = 0, sum = 0;
      for (uint32_t j = 0; j < n; ++j) {
        const double v = (m.at(0, i, j) + m.at(1, i, j) + m.at(2, i, j)) / 3;
        sum += v;
        if (!stored[size_t(i / 16) * c.blockRows + j / 16]) dropped += v;
      }
      ASSERT_LE(dropped, budget * sum * (1 + 1e-9)) << "row " << i << ", budget " << budget;
    }
    for (uint32_t seed : {3u, 4u}) {
      const std::vector<glm::vec3> x = randomVector(n, seed);
      const std::vector<glm::dvec3> y = multiply(c, x), exact = multiply(m, x);
      for (uint32_t i = 0; i < n; ++i)
        for (int ch = 0; ch < 3; ++ch)
          ASSERT_LE(std::abs(y[i][ch] - exact[i][ch]), budget * rowSum[i][ch] + 0.01 * exact[i][ch])
              << "row " << i << ", budget " << budget;
    }
  }
  for (double bad : {-1e-3, kMaxDropBudget * 1.5, double(NAN)}) {
    EXPECT_THROW(compressMatrix(m, 16, 2, bad), Error) << bad;
    EXPECT_THROW(checkDropBudget(bad, "test"), Error) << bad;
  }
}

TEST(Compression, ErrorMeasureFollowsItsDefinition) {
  // A 2 x 2 matrix whose compression is exact except for a known entry.
  DenseRGB exact = zeroMatrix(2);
  set(exact, 0, 0, glm::vec3(1.0f));
  set(exact, 1, 1, glm::vec3(1.0f));
  const CompressedMatrix c = compressMatrix(exact, 8, 1);
  const std::vector<glm::vec3> x = {glm::vec3(1.0f), glm::vec3(1.0f)};
  EXPECT_EQ(measureCompressionError(c, exact, {x}).max, 0.0);
  DenseRGB other = exact;
  set(other, 1, 1, glm::vec3(1.25f));  // y_1 = 3.75 exact, 3 compressed: e = 0.75 / 3.75
  const CompressionError e = measureCompressionError(c, other, {x});
  EXPECT_NEAR(e.max, 0.2, 1e-6);
  EXPECT_NEAR(e.mean, 0.1, 1e-6);
  // A patch far darker than the mean is measured against 1e-3 of the mean.
  DenseRGB dark = exact;
  set(dark, 1, 1, glm::vec3(1e-9f));
  const CompressedMatrix cd = compressMatrix(dark, 8, 1);
  EXPECT_LT(measureCompressionError(cd, dark, {x}).max, 1e-3);
  // meanLit counts only the patches with at least 1 % of the mean light: here patch 0.
  const CompressionError ed = measureCompressionError(c, dark, {x});
  EXPECT_DOUBLE_EQ(ed.litShare, 0.5);
  EXPECT_DOUBLE_EQ(ed.meanLit, 0.0);  // patch 0 is exact; patch 1 (1e-9 of the light) is not counted
  EXPECT_GT(ed.mean, 0.0);
  EXPECT_THROW(measureCompressionError(c, zeroMatrix(3), {x}), Error);
}

TEST(Compression, MergedErrorsEqualOneMeasureOfAllInputs) {
  // The bench measures each input alone and merges: the same numbers as one measure of both.
  const Box box = closedBox(6, true);
  const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2)[0];
  const CompressedMatrix c = compressMatrix(T, 16, 2);
  const std::vector<glm::vec3> a = lightInput(box), r = randomVector(T.n, 9);
  const CompressionError both = measureCompressionError(c, T, {a, r});
  const CompressionError merged =
      mergeCompressionErrors({measureCompressionError(c, T, {a}), measureCompressionError(c, T, {r})});
  EXPECT_EQ(merged.samples, 2u * T.n);
  EXPECT_NEAR(merged.mean, both.mean, 1e-12);
  EXPECT_EQ(merged.max, both.max);
  EXPECT_NEAR(merged.energy, both.energy, 1e-12);
  EXPECT_NEAR(merged.meanLit, both.meanLit, 1e-12);
  EXPECT_NEAR(merged.litShare, both.litShare, 1e-12);
  EXPECT_GT(both.mean, 0.0);
}

// The first bounce outside the matrix: auto separates where F's entries (8 bytes) weigh at
// most a quarter of T's non-zero blocks and K > 1; T - F clamps at 0; T x = the blocks' part
// plus F x.
TEST(Compression, FirstBounceOutsideTheMatrix) {
  const uint32_t n = 64;
  const DenseRGB T = randomDense(n, 5);  // every 16 x 16 block non-zero: 16 blocks of 288 bytes (on the GPU)
  SparseMatrix F;
  F.rows = F.cols = n;
  F.rowStart.push_back(0);
  for (uint32_t i = 0; i < n; ++i) {
    F.column.push_back((i * 7) % n);
    F.value.push_back(0.5f * T.at(0, i, (i * 7) % n));
    F.rowStart.push_back(F.value.size());
  }
  EXPECT_TRUE(separatesFirstBounce(FirstBounce::Auto, kInfiniteBounces, F, T, 16));  // 512 <= 1152 bytes
  EXPECT_FALSE(separatesFirstBounce(FirstBounce::Auto, 1, F, T, 16));                // K = 1: T is F
  EXPECT_FALSE(separatesFirstBounce(FirstBounce::InMatrix, 3, F, T, 16));
  EXPECT_TRUE(separatesFirstBounce(FirstBounce::Separate, 1, F, T, 16));
  SparseMatrix dense = F;  // three entries a row: 1536 bytes, more than a quarter
  dense.column.clear(), dense.value.clear(), dense.rowStart.assign(1, 0);
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t k = 0; k < 3; ++k) dense.column.push_back(k * 20 + i % 20), dense.value.push_back(0.0f);
    dense.rowStart.push_back(dense.value.size());
  }
  EXPECT_FALSE(separatesFirstBounce(FirstBounce::Auto, 3, dense, T, 16));

  DenseRGB rest = T;
  subtractFirstBounce(rest, F);
  SparseMatrix big = F;  // more than the entry: clamped at 0, never negative
  for (float& v : big.value) v *= 4.0f;
  DenseRGB clamped = T;
  subtractFirstBounce(clamped, big);
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t j = (i * 7) % n;
    EXPECT_FLOAT_EQ(rest.at(0, i, j), T.at(0, i, j) - F.value[i]);
    EXPECT_GE(clamped.at(1, i, j), 0.0f);
  }
  CompressedMatrix c = compressMatrix(rest, 16);
  c.firstBounceSeparate = true;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec3> x(n);
  for (glm::vec3& v : x) v = {u(rng), u(rng), u(rng)};
  const std::vector<glm::dvec3> blocks = multiply(c, x), all = multiplyTransport(c, F, x);
  for (uint32_t i = 0; i < n; ++i)
    EXPECT_NEAR(all[i].x - blocks[i].x, double(F.value[i]) * x[(i * 7) % n].x, 1e-9) << i;
  EXPECT_LT(measureCompressionError(c, T, {x}, &F).mean, 0.02);
  EXPECT_THROW(measureCompressionError(c, T, {x}), Error);  // the first bounce is needed
  SparseMatrix wrong = F;
  wrong.rows = n - 1;
  EXPECT_THROW(multiplyTransport(c, wrong, x), Error);
  EXPECT_EQ(firstBounceBytes(c, F), 8u * n + 4u * (n + 1));
  EXPECT_EQ(storedBytes(c, F), c.bytes() + firstBounceBytes(c, F));
  // The helper the bake uses: T - F in place, the flag set, light within the same bound.
  DenseRGB inPlace = T;
  const CompressedMatrix h = compressWithoutFirstBounce(inPlace, F, 16);
  EXPECT_TRUE(h.firstBounceSeparate);
  EXPECT_EQ(inPlace.channel[0], rest.channel[0]);
  EXPECT_LT(measureCompressionError(h, T, {x}, &F).mean, 0.02);
  EXPECT_EQ(parseFirstBounce("in-matrix"), FirstBounce::InMatrix);
  EXPECT_THROW(parseFirstBounce("both"), Error);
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

// Numbers for the report (not run by default): --gtest_also_run_disabled_tests.
TEST(Compression, DISABLED_LargeBox) {
  for (bool saturated : {true, false}) {
    const Box box = closedBox(26, saturated);
    TransportStats stats;
    const DenseRGB T = transportMatrices(box.F, box.albedo, {kInfiniteBounces}, 2, {}, &stats)[0];
    std::vector<glm::vec3> spot(T.n, glm::vec3(0.0f));
    spot[T.n / 3] = glm::vec3(10.0f);
    for (uint32_t b : {8u, 16u}) {
      const CompressedMatrix c = compressMatrix(T, b, 2);
      std::printf("box %u patches (%s), block%u: %.2fx smaller\n", T.n, saturated ? "saturated" : "mild", b,
                  double(T.bytes()) / double(c.bytes()));
      const char* names[3] = {"random", "light", "spot"};
      const std::vector<glm::vec3> inputs[3] = {randomVector(T.n, 6), lightInput(box), spot};
      for (int k = 0; k < 3; ++k) {
        const CompressionError e = measureCompressionError(c, T, {inputs[k]});
        std::printf("  %-6s B0: mean %.3f %%, max %.3f %%\n", names[k], 100 * e.mean, 100 * e.max);
      }
    }
  }
}
