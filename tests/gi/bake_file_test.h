#pragma once
// What the bake-file tests share (tests/gi/gi_bake_file*.cpp): a small synthetic bake with every
// section filled, an exact comparison of two bakes, byte-level access to a file, and a fixture
// with a temporary directory per test.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "engine/bake/bake_file.h"
#include "engine/error.h"

namespace bounce::bake {

namespace fs = std::filesystem;

// A small but complete bake with every section filled, sizes that are not multiples of the
// block size, and values that round-trip only if every bit is kept.
inline Bake syntheticBake(Compression compression, uint32_t n = 37) {
  std::mt19937 rng(1234 + n);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Bake b;
  b.params.patches.targetCount = 40;
  b.params.patches.samplesPerPatch = 3;
  b.params.formFactors.raysPerPatch = 256;
  b.params.formFactors.seed = 7;
  b.params.bounces = kInfiniteBounces;
  b.params.compression = compression;
  b.sceneHash = 0x0123456789abcdefull;
  PatchSet& ps = b.patches;
  ps.patchSize = 0.1234567f;
  ps.samplesPerPatch = 3;
  const uint32_t trianglesPerPatch = 2;
  for (uint32_t i = 0; i < n; ++i) {
    Patch p;
    p.centre = {u(rng), u(rng) * 3, -u(rng)};
    p.area = 0.01f + u(rng);
    p.normal = glm::normalize(glm::vec3(u(rng) - 0.5f, 1, u(rng) - 0.5f));
    p.material = i % 5;
    p.albedo = {u(rng), u(rng), u(rng)};
    p.firstTriangle = i * trianglesPerPatch;
    p.emission = i == 3 ? glm::vec3(17.5f, 12, 4.25f) : glm::vec3(0);
    p.triangleCount = trianglesPerPatch;
    ps.patches.push_back(p);
    for (uint32_t t = 0; t < trianglesPerPatch; ++t) {
      ps.triangles.push_back(i * trianglesPerPatch + t);
      ps.trianglePatch.push_back(i);
    }
    for (uint32_t s = 0; s < ps.samplesPerPatch; ++s) ps.samples.push_back({p.centre + u(rng) * 0.01f, p.normal});
  }
  for (uint32_t v = 0; v < 3 * n; ++v) {
    VertexPatchWeights w;
    w.patch[0] = v % n;
    w.patch[1] = (v * 7 + 1) % n;
    w.weight[0] = 0.25f + 0.5f * u(rng);
    w.weight[1] = 1.0f - w.weight[0];
    ps.vertexWeights.push_back(w);
  }
  SparseMatrix& F = b.formFactors;
  F.rows = F.cols = n;
  F.rowStart.push_back(0);
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < n; ++j)
      if (j != i && (i * 31 + j * 17) % 3 == 0) {
        F.column.push_back(j);
        F.value.push_back(u(rng) * 0.1f);
      }
    F.rowStart.push_back(F.column.size());
  }
  b.formFactorStats = {0.97, 1.02, 0.999, 0.0123, 123456789012ull, 1.5};
  if (compression == Compression::None) {
    b.dense.n = n;
    for (auto& c : b.dense.channel) {
      c.resize(size_t(n) * n);
      for (float& x : c) x = u(rng) * 1e-3f;
    }
  } else {
    CompressedMatrix& M = b.matrix;
    M.n = n;
    M.blockSize = compression == Compression::Block8 ? 8 : 16;
    M.blockRows = (n + M.blockSize - 1) / M.blockSize;
    M.globalScale = 0.0625f;
    M.blockRowStart.push_back(0);
    for (uint32_t r = 0; r < M.blockRows; ++r) {
      for (uint32_t c = 0; c < M.blockRows; ++c)
        if ((r + c) % 2 == 0) {
          M.blockColumn.push_back(c);
          M.blockData.push_back(0x3c003800u);  // half 0.5, 1.0
          M.blockData.push_back(0x2e663a00u);  // half 0.75, 0.1
          M.blockData.push_back(0x00002e66u);  // half 0.1, 0
          for (uint32_t w = 3; w < M.wordsPerBlock(); ++w) M.blockData.push_back(rng());
        }
      M.blockRowStart.push_back(M.blockColumn.size());
    }
    for (uint32_t i = 0; i < n; ++i)
      for (int c = 0; c < 4; ++c) {
        M.rowColour.push_back(c < 3 ? 0.5f + u(rng) : 0.0f);
        M.columnColour.push_back(c < 3 ? 0.5f + u(rng) : 0.0f);
      }
  }
  b.stageSeconds = {{"patches", 0.25}, {"form factors", 3.5}, {"transport", 1.125}, {"compression", 0.0625}};
  return b;
}

inline void expectSameBake(const Bake& a, const Bake& b) {
  EXPECT_EQ(a.params.patches.patchSize, b.params.patches.patchSize);
  EXPECT_EQ(a.params.patches.targetCount, b.params.patches.targetCount);
  EXPECT_EQ(a.params.patches.samplesPerPatch, b.params.patches.samplesPerPatch);
  EXPECT_EQ(a.params.formFactors.raysPerPatch, b.params.formFactors.raysPerPatch);
  EXPECT_EQ(a.params.formFactors.seed, b.params.formFactors.seed);
  EXPECT_EQ(a.params.bounces, b.params.bounces);
  EXPECT_EQ(a.params.compression, b.params.compression);
  EXPECT_EQ(a.params.vertexGather.rays, b.params.vertexGather.rays);
  EXPECT_EQ(a.vertexGather.rows, b.vertexGather.rows);
  EXPECT_EQ(a.vertexGather.cols, b.vertexGather.cols);
  EXPECT_EQ(a.vertexGather.rowStart, b.vertexGather.rowStart);
  EXPECT_EQ(a.vertexGather.column, b.vertexGather.column);
  EXPECT_EQ(a.vertexGather.value, b.vertexGather.value);
  EXPECT_EQ(a.params.senderSamples, b.params.senderSamples);
  EXPECT_EQ(a.senderFormFactors.rows, b.senderFormFactors.rows);
  EXPECT_EQ(a.senderFormFactors.cols, b.senderFormFactors.cols);
  EXPECT_EQ(a.senderFormFactors.rowStart, b.senderFormFactors.rowStart);
  EXPECT_EQ(a.senderFormFactors.column, b.senderFormFactors.column);
  EXPECT_EQ(a.senderFormFactors.value, b.senderFormFactors.value);
  EXPECT_EQ(a.sceneHash, b.sceneHash);
  const PatchSet &p = a.patches, &q = b.patches;
  EXPECT_EQ(p.patchSize, q.patchSize);
  ASSERT_EQ(p.patches.size(), q.patches.size());
  for (size_t i = 0; i < p.patches.size(); ++i) {
    const Patch &x = p.patches[i], &y = q.patches[i];
    EXPECT_EQ(x.centre, y.centre);
    EXPECT_EQ(x.area, y.area);
    EXPECT_EQ(x.normal, y.normal);
    EXPECT_EQ(x.material, y.material);
    EXPECT_EQ(x.albedo, y.albedo);
    EXPECT_EQ(x.firstTriangle, y.firstTriangle);
    EXPECT_EQ(x.emission, y.emission);
    EXPECT_EQ(x.triangleCount, y.triangleCount);
  }
  EXPECT_EQ(p.triangles, q.triangles);
  EXPECT_EQ(p.trianglePatch, q.trianglePatch);
  EXPECT_EQ(p.samplesPerPatch, q.samplesPerPatch);
  ASSERT_EQ(p.samples.size(), q.samples.size());
  for (size_t i = 0; i < p.samples.size(); ++i) {
    EXPECT_EQ(p.samples[i].position, q.samples[i].position);
    EXPECT_EQ(p.samples[i].normal, q.samples[i].normal);
  }
  ASSERT_EQ(p.vertexWeights.size(), q.vertexWeights.size());
  for (size_t i = 0; i < p.vertexWeights.size(); ++i)
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(p.vertexWeights[i].patch[k], q.vertexWeights[i].patch[k]);
      EXPECT_EQ(p.vertexWeights[i].weight[k], q.vertexWeights[i].weight[k]);
    }
  EXPECT_EQ(a.formFactors.rows, b.formFactors.rows);
  EXPECT_EQ(a.formFactors.cols, b.formFactors.cols);
  EXPECT_EQ(a.formFactors.rowStart, b.formFactors.rowStart);
  EXPECT_EQ(a.formFactors.column, b.formFactors.column);
  EXPECT_EQ(a.formFactors.value, b.formFactors.value);
  EXPECT_EQ(a.formFactorStats.rowSumMin, b.formFactorStats.rowSumMin);
  EXPECT_EQ(a.formFactorStats.rowSumMax, b.formFactorStats.rowSumMax);
  EXPECT_EQ(a.formFactorStats.rowSumMean, b.formFactorStats.rowSumMean);
  EXPECT_EQ(a.formFactorStats.reciprocityError, b.formFactorStats.reciprocityError);
  EXPECT_EQ(a.formFactorStats.rays, b.formFactorStats.rays);
  EXPECT_EQ(a.formFactorStats.seconds, b.formFactorStats.seconds);
  EXPECT_EQ(a.matrix.n, b.matrix.n);
  EXPECT_EQ(a.matrix.blockSize, b.matrix.blockSize);
  EXPECT_EQ(a.matrix.blockRows, b.matrix.blockRows);
  EXPECT_EQ(a.matrix.globalScale, b.matrix.globalScale);
  EXPECT_EQ(a.matrix.firstBounceSeparate, b.matrix.firstBounceSeparate);
  EXPECT_EQ(a.params.firstBounce, b.params.firstBounce);
  EXPECT_EQ(a.matrix.blockRowStart, b.matrix.blockRowStart);
  EXPECT_EQ(a.matrix.blockColumn, b.matrix.blockColumn);
  EXPECT_EQ(a.matrix.blockData, b.matrix.blockData);
  EXPECT_EQ(a.matrix.rowColour, b.matrix.rowColour);
  EXPECT_EQ(a.matrix.columnColour, b.matrix.columnColour);
  EXPECT_EQ(a.dense.n, b.dense.n);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(a.dense.channel[c], b.dense.channel[c]);
  EXPECT_EQ(a.stageSeconds, b.stageSeconds);
}

inline std::vector<uint8_t> readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void writeBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

template <class T>
void put(std::vector<uint8_t>& bytes, size_t offset, T v) {
  std::memcpy(bytes.data() + offset, &v, sizeof v);  // the tests run on little-endian hosts
}

// Recomputes both checksums, as a writer with a bug (or a forger) would: the content checks,
// not the checksum, must then find the problem.
inline void reseal(std::vector<uint8_t>& bytes) {
  put<uint64_t>(bytes, kBakePayloadChecksumOffset,
                bakeChecksum(bytes.data() + kBakeHeaderBytes, bytes.size() - kBakeHeaderBytes));
  put<uint64_t>(bytes, kBakeHeaderChecksumOffset, 0);
  put<uint64_t>(bytes, kBakeHeaderChecksumOffset, bakeChecksum(bytes.data(), kBakeHeaderBytes));
}

// Payload offsets of the synthetic bake's sections (the order of bake_file_write.cpp's writer).
struct Offsets {
  size_t patchCount, triangleCount, vertexWeights, rowStart, columns, blockData, dense;
};
inline Offsets offsetsOf(const Bake& b) {
  Offsets o;
  size_t at = kBakeHeaderBytes + 4;
  o.patchCount = at;
  at += 8 + 64 * b.patches.patches.size();
  o.triangleCount = at;
  at += 8 + 4 * b.patches.triangles.size();
  at += 8 + 4 * b.patches.trianglePatch.size() + 4;
  at += 8 + 24 * b.patches.samples.size();
  o.vertexWeights = at;
  at += 8 + 32 * b.patches.vertexWeights.size() + 8;
  o.rowStart = at;
  at += 8 + 8 * b.formFactors.rowStart.size();
  o.columns = at;
  at += 8 + 4 * b.formFactors.column.size() + 8 + 4 * b.formFactors.value.size() + 48 + 20;  // + the matrix header
  at += 8 + 4 * b.matrix.blockRowStart.size() + 8 + 4 * b.matrix.blockColumn.size();
  o.blockData = at;
  at += 8 + 4 * b.matrix.blockData.size();
  at += 8 + 4 * b.matrix.rowColour.size() + 8 + 4 * b.matrix.columnColour.size() + 4;
  o.dense = at;
  return o;
}

class BakeFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("bounce-gi-bake-file-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Expects Corrupt with a message naming the file (and `what` when given).
  void expectCorrupt(const fs::path& file, const Bake& b, const std::string& what = "") {
    const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
    EXPECT_EQ(r.state, BakeFileState::Corrupt) << r.message;
    EXPECT_FALSE(r.bake);
    EXPECT_NE(r.message.find(file.string() + ": corrupt ("), std::string::npos) << r.message;
    if (!what.empty()) {
      EXPECT_NE(r.message.find(what), std::string::npos) << r.message;
    }
  }

  fs::path dir_;
};

}  // namespace bounce::bake
