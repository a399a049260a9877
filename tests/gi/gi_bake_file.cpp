// The bake file: exact round trips, and every kind of damage, truncation and staleness is
// reported (naming the file) instead of trusted, crashed on or allocated for.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "engine/bake/bake_file.h"
#include "engine/bake/bake_scene.h"
#include "engine/error.h"
#include "engine/scene/scene.h"

namespace bounce::bake {
namespace {

namespace fs = std::filesystem;

// A small but complete bake with every section filled, sizes that are not multiples of the
// block size, and values that round-trip only if every bit is kept.
Bake syntheticBake(Compression compression, uint32_t n = 37) {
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

void expectSameBake(const Bake& a, const Bake& b) {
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

std::vector<uint8_t> readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

template <class T>
void put(std::vector<uint8_t>& bytes, size_t offset, T v) {
  std::memcpy(bytes.data() + offset, &v, sizeof v);  // the tests run on little-endian hosts
}

// Recomputes both checksums, as a writer with a bug (or a forger) would: the content checks,
// not the checksum, must then find the problem.
void reseal(std::vector<uint8_t>& bytes) {
  put<uint64_t>(bytes, kBakePayloadChecksumOffset,
                bakeChecksum(bytes.data() + kBakeHeaderBytes, bytes.size() - kBakeHeaderBytes));
  put<uint64_t>(bytes, kBakeHeaderChecksumOffset, 0);
  put<uint64_t>(bytes, kBakeHeaderChecksumOffset, bakeChecksum(bytes.data(), kBakeHeaderBytes));
}

// Payload offsets of the synthetic bake's sections (the order of bake_file.cpp's writer).
struct Offsets {
  size_t patchCount, triangleCount, vertexWeights, rowStart, columns, blockData, dense;
};
Offsets offsetsOf(const Bake& b) {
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

TEST_F(BakeFileTest, CompressedRoundTripIsExact) {
  for (Compression c : {Compression::Block16, Compression::Block8}) {
    const Bake b = syntheticBake(c);
    const fs::path file = dir_ / "compressed.bounce-bake";
    writeBakeFile(file, b);
    EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
    const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
    ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
    ASSERT_TRUE(r.bake);
    expectSameBake(b, *r.bake);
    EXPECT_GT(r.bake->matrix.blockCount(), 0u);
  }
}

// A vertex gather (rows of ray counts / R per render vertex) survives the file; one whose
// values are no ray counts, or whose rays differ from the request, is refused.
TEST_F(BakeFileTest, VertexGatherRoundTripAndStale) {
  Bake b = syntheticBake(Compression::Block16);
  const uint32_t V = uint32_t(b.patches.vertexWeights.size()), n = uint32_t(b.patches.size()), R = 32;
  b.params.vertexGather.rays = R;
  b.vertexGather.rows = V;
  b.vertexGather.cols = n;
  b.vertexGather.rowStart.push_back(0);
  for (uint32_t v = 0; v < V; ++v) {
    for (uint32_t j = v % 3; j < n; j += 5) {
      b.vertexGather.column.push_back(j);
      b.vertexGather.value.push_back(float(1 + (v + j) % 7) / float(R));
    }
    b.vertexGather.rowStart.push_back(b.vertexGather.column.size());
  }
  const fs::path file = dir_ / "vertex-gather.bounce-bake";
  writeBakeFile(file, b);
  const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  expectSameBake(b, *r.bake);
  BakeParams p = b.params;
  p.vertexGather.rays = 0;
  const BakeFileResult s = readBakeFile(file, b.sceneHash, p);
  EXPECT_EQ(s.state, BakeFileState::Stale);
  EXPECT_NE(s.message.find("made for 32 vertex-gather rays, 0 asked"), std::string::npos) << s.message;
  b.vertexGather.value[3] = 0.3f / float(R);  // not a whole number of rays
  EXPECT_THROW(writeBakeFile(dir_ / "bad.bounce-bake", b), Error);
}

TEST_F(BakeFileTest, DenseRoundTripIsExact) {
  const Bake b = syntheticBake(Compression::None);
  const fs::path file = dir_ / "dense.bounce-bake";
  writeBakeFile(file, b);
  const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  expectSameBake(b, *r.bake);
  // Header + the dense matrix alone: the file holds what it says and no more than a few KB else.
  EXPECT_GT(fs::file_size(file), b.dense.bytes());
  EXPECT_LT(fs::file_size(file), b.dense.bytes() + 16384);
}

TEST_F(BakeFileTest, OnlyTheMatrixTheCompressionCallsForIsStored) {
  Bake b = syntheticBake(Compression::Block16);
  b.dense = syntheticBake(Compression::None).dense;  // left over by a caller: not written
  const fs::path file = dir_ / "both.bounce-bake";
  writeBakeFile(file, b);
  const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  EXPECT_EQ(r.bake->dense.n, 0u);
  EXPECT_TRUE(r.bake->dense.channel[0].empty());
  EXPECT_EQ(r.bake->matrix.blockData, b.matrix.blockData);
}

TEST_F(BakeFileTest, ReplacesAnExistingFile) {
  const fs::path file = dir_ / "replace.bounce-bake";
  Bake a = syntheticBake(Compression::Block16, 20);
  writeBakeFile(file, a);
  const Bake b = syntheticBake(Compression::Block16, 45);
  writeBakeFile(file, b);
  const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  EXPECT_EQ(r.bake->patches.size(), 45u);
}

TEST_F(BakeFileTest, MissingFile) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "nothing-here.bounce-bake";
  const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  EXPECT_EQ(r.state, BakeFileState::Missing);
  EXPECT_EQ(r.message, file.string() + ": not found");
  EXPECT_FALSE(r.bake);
}

TEST_F(BakeFileTest, EveryHeaderByteIsChecked) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "header.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  for (size_t i = 0; i < kBakeHeaderBytes; ++i)
    for (uint8_t flip : {uint8_t(0x01), uint8_t(0x80)}) {
      std::vector<uint8_t> bad = good;
      bad[i] ^= flip;
      writeBytes(file, bad);
      SCOPED_TRACE("header byte " + std::to_string(i));
      expectCorrupt(file, b, i < 8 ? "magic" : "");
    }
}

TEST_F(BakeFileTest, PayloadDamageFailsTheChecksum) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "payload.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  const size_t payload = good.size() - kBakeHeaderBytes;
  ASSERT_GT(payload, 1000u);
  for (size_t k = 0; k <= 64; ++k) {
    const size_t i = kBakeHeaderBytes + std::min(payload - 1, k * payload / 64);
    std::vector<uint8_t> bad = good;
    bad[i] ^= uint8_t(1u << (k % 8));
    writeBytes(file, bad);
    SCOPED_TRACE("file byte " + std::to_string(i));
    expectCorrupt(file, b, "checksum");
  }
  // Two words swapped (same bytes, other order) is damage too.
  std::vector<uint8_t> swapped = good;
  std::swap_ranges(swapped.begin() + kBakeHeaderBytes, swapped.begin() + kBakeHeaderBytes + 8,
                   swapped.begin() + kBakeHeaderBytes + 64);
  writeBytes(file, swapped);
  expectCorrupt(file, b, "checksum");
}

TEST_F(BakeFileTest, TruncationAtAnyLength) {
  const Bake b = syntheticBake(Compression::None);
  const fs::path file = dir_ / "truncated.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  for (size_t length : {size_t(0), size_t(1), size_t(7), size_t(8), size_t(12), size_t(23), size_t(24), size_t(40),
                        size_t(79), size_t(80), size_t(81), size_t(88), good.size() / 2, good.size() - 9,
                        good.size() - 1}) {
    writeBytes(file, {good.begin(), good.begin() + length});
    SCOPED_TRACE("length " + std::to_string(length));
    expectCorrupt(file, b, length == 0 ? "empty" : length < kBakeHeaderBytes ? "header" : "truncated");
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  writeBytes(file, longer);
  expectCorrupt(file, b, "1 bytes after the payload");
}

TEST_F(BakeFileTest, HugeCountsAreRejectedBeforeAllocating) {
  const Bake b = syntheticBake(Compression::Block16);
  const Offsets o = offsetsOf(b);
  const fs::path file = dir_ / "huge.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  ASSERT_EQ(good[o.patchCount], b.patches.size());  // the offsets match the writer's layout
  ASSERT_EQ(good[o.triangleCount], b.patches.triangles.size());
  struct Case {
    size_t offset;
    uint64_t count;
    const char* what;
  };
  for (const Case& c : {Case{o.patchCount, 1ull << 60, "patches: 1152921504606846976 elements"},
                        Case{o.patchCount, ~0ull, "patches: "},
                        Case{o.triangleCount, 1ull << 35, "patch triangles: 34359738368 elements"},
                        Case{o.vertexWeights, 3ull << 40, "vertex weights: "},
                        Case{o.rowStart, 1ull << 62, "form-factor row starts: "},
                        Case{o.blockData, 50ull << 30, "block data: "}}) {
    std::vector<uint8_t> bad = good;
    put<uint64_t>(bad, c.offset, c.count);
    writeBytes(file, bad);
    expectCorrupt(file, b, "checksum");  // as damaged, first
    reseal(bad);
    writeBytes(file, bad);
    SCOPED_TRACE(c.what);
    expectCorrupt(file, b, c.what);  // with a valid checksum: the count check, no allocation
  }
}

TEST_F(BakeFileTest, InconsistentContentWithAValidChecksum) {
  Bake b = syntheticBake(Compression::Block16);
  const Offsets o = offsetsOf(b);
  const fs::path file = dir_ / "inconsistent.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  const size_t n = b.patches.size();
  auto check = [&](auto mutate, const std::string& what) {
    std::vector<uint8_t> bad = good;
    mutate(bad);
    reseal(bad);
    writeBytes(file, bad);
    SCOPED_TRACE(what);
    expectCorrupt(file, b, what);
  };
  // rowStart[2] below rowStart[1]
  check([&](auto& v) { put<uint64_t>(v, o.rowStart + 8 + 2 * 8, 0); }, "rowStart decreases at 2");
  check([&](auto& v) { put<uint32_t>(v, o.columns + 8, uint32_t(n)); }, "column 37 out of range");
  check([&](auto& v) { put<uint32_t>(v, o.vertexWeights + 8 + 4, uint32_t(n + 5)); }, "weights patch 42 of 37");
  check([&](auto& v) { put<float>(v, o.vertexWeights + 8 + 16, NAN); }, "vertex 0 has weight nan");
  check([&](auto& v) { put<float>(v, o.patchCount + 8 + 12, INFINITY); }, "patch 0 has a non-finite value");
  check([&](auto& v) { put<uint32_t>(v, o.blockData + 8, 0x7c00u); }, "non-finite scale");
  // One block-row start beyond the stored blocks.
  const size_t blockRowStart = o.blockData - 8 - 4 * b.matrix.blockColumn.size() - 4 * b.matrix.blockRowStart.size();
  check([&](auto& v) { put<uint32_t>(v, blockRowStart + 4 * b.matrix.blockRows, 1000); }, "blockRowStart ends at 1000");
  // A block data count that fits the file but not the blocks: the later sections shift.
  check([&](auto& v) { put<uint64_t>(v, o.blockData, b.matrix.blockData.size() - 1); }, "");

  Bake dense = syntheticBake(Compression::None);
  writeBakeFile(file, dense);
  std::vector<uint8_t> bad = readBytes(file);
  put<float>(bad, offsetsOf(dense).dense + 8 + 100 * 4, NAN);
  reseal(bad);
  writeBytes(file, bad);
  expectCorrupt(file, dense, "dense matrix channel 0 has a non-finite value");
}

TEST_F(BakeFileTest, OtherSceneOrParametersAreStale) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "stale.bounce-bake";
  writeBakeFile(file, b);
  auto stale = [&](uint64_t hash, const BakeParams& p, const std::string& what) {
    const BakeFileResult r = readBakeFile(file, hash, p);
    EXPECT_EQ(r.state, BakeFileState::Stale) << r.message;
    EXPECT_FALSE(r.bake);
    EXPECT_EQ(r.message.rfind(file.string() + ": stale (", 0), 0u) << r.message;
    EXPECT_NE(r.message.find(what), std::string::npos) << r.message;
  };
  stale(b.sceneHash ^ 1, b.params, "made for another scene: hash 0123456789abcdef, this scene 0123456789abcdee");
  BakeParams p = b.params;
  p.patches.targetCount = 4096;
  stale(b.sceneHash, p, "made for 40 patches, 4096 asked");
  p = b.params;
  p.patches.patchSize = 0.05f;
  stale(b.sceneHash, p, "made for 40 patches, patch size 0.0500000007 asked");
  p = b.params;
  p.patches.samplesPerPatch = 16;
  stale(b.sceneHash, p, "made for 3 samples per patch, 16 asked");
  p = b.params;
  p.formFactors.raysPerPatch = 1024;
  stale(b.sceneHash, p, "made for 256 rays per patch, 1024 asked");
  p = b.params;
  p.formFactors.seed = 8;
  stale(b.sceneHash, p, "made for seed 7, 8 asked");
  p = b.params;
  p.bounces = 3;
  stale(b.sceneHash, p, "made for inf bounces, 3 asked");
  p = b.params;
  p.dropBudget = 0.002f;
  stale(b.sceneHash, p, "made for drop budget 0, 0.00200000009 asked");
  p = b.params;
  p.compression = Compression::None;
  stale(b.sceneHash, p, "made for compression block16, none asked");
  p.formFactors.raysPerPatch = 64;
  stale(b.sceneHash, p, "made for 256 rays per patch, 64 asked; made for compression block16, none asked");

  // Threads are no part of a bake's identity; the loaded bake keeps the jobs asked for.
  p = b.params;
  p.formFactors.jobs = 3;
  const BakeFileResult ok = readBakeFile(file, b.sceneHash, p);
  ASSERT_EQ(ok.state, BakeFileState::Ok) << ok.message;
  EXPECT_EQ(ok.bake->params.formFactors.jobs, 3u);

  // A size-defined bake does not care about the target count.
  Bake sized = b;
  sized.params.patches.patchSize = 0.25f;
  writeBakeFile(file, sized);
  p = sized.params;
  p.patches.targetCount = 999;
  EXPECT_EQ(readBakeFile(file, b.sceneHash, p).state, BakeFileState::Ok);
  p.patches.patchSize = 0.5f;
  stale(b.sceneHash, p, "made for patch size 0.25, 0.5 asked");
}

TEST_F(BakeFileTest, DropBudgetOutOfRangeIsCorrupt) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "drop.bounce-bake";
  writeBakeFile(file, b);
  std::vector<uint8_t> bytes = readBytes(file);
  put<float>(bytes, 80, 0.5f);
  reseal(bytes);
  writeBytes(file, bytes);
  const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  EXPECT_EQ(r.state, BakeFileState::Corrupt) << r.message;
  EXPECT_NE(r.message.find("drop budget 0.5"), std::string::npos) << r.message;
  // A dense bake has no blocks to drop: its budget is no part of its identity.
  const Bake d = syntheticBake(Compression::None);
  writeBakeFile(file, d);
  BakeParams p = d.params;
  p.dropBudget = 0.01f;
  EXPECT_EQ(readBakeFile(file, d.sceneHash, p).state, BakeFileState::Ok);
}

// The first bounce outside the matrix: the flag and the mode survive the file; another mode
// is stale; a mode code or flag out of range, or a flag its mode contradicts, is corrupt.
TEST_F(BakeFileTest, FirstBounceRoundTripStaleAndCorrupt) {
  Bake b = syntheticBake(Compression::Block16);
  b.params.firstBounce = FirstBounce::Separate;
  b.params.senderSamples = false;  // SenderSamplesRoundTripStaleAndCorrupt has them
  b.matrix.firstBounceSeparate = true;
  const fs::path file = dir_ / "first.bounce-bake";
  writeBakeFile(file, b);
  BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  expectSameBake(b, *r.bake);
  EXPECT_TRUE(r.bake->matrix.firstBounceSeparate);
  BakeParams p = b.params;
  p.firstBounce = FirstBounce::Auto;
  r = readBakeFile(file, b.sceneHash, p);
  EXPECT_EQ(r.state, BakeFileState::Stale) << r.message;
  EXPECT_NE(r.message.find("made for first bounce separate, auto asked"), std::string::npos) << r.message;
  const std::vector<uint8_t> good = readBytes(file);
  std::vector<uint8_t> bytes = good;
  put<uint32_t>(bytes, 84, 7);
  reseal(bytes);
  writeBytes(file, bytes);
  r = readBakeFile(file, b.sceneHash, b.params);
  EXPECT_EQ(r.state, BakeFileState::Corrupt) << r.message;
  EXPECT_NE(r.message.find("first-bounce code 7"), std::string::npos) << r.message;
  // The mode says in the matrix, the matrix says outside.
  bytes = good;
  put<uint32_t>(bytes, 84, uint32_t(FirstBounce::InMatrix));
  reseal(bytes);
  writeBytes(file, bytes);
  p.firstBounce = FirstBounce::InMatrix;
  r = readBakeFile(file, b.sceneHash, p);
  EXPECT_EQ(r.state, BakeFileState::Corrupt) << r.message;
  EXPECT_NE(r.message.find("first bounce outside the matrix"), std::string::npos) << r.message;
  // A bake that breaks the rule is not written.
  Bake bad = b;
  bad.params.firstBounce = FirstBounce::InMatrix;
  EXPECT_THROW(writeBakeFile(dir_ / "bad.bounce-bake", bad), Error);
}

// The first bounce over sender samples: F's entries split over (patch, sample) columns, stored
// and checked against F; another setting is stale, sums that differ from F or missing rows are
// not written.
TEST_F(BakeFileTest, SenderSamplesRoundTripStaleAndCorrupt) {
  Bake b = syntheticBake(Compression::Block16);
  b.params.firstBounce = FirstBounce::Separate;
  b.params.senderSamples = true;
  b.matrix.firstBounceSeparate = true;
  const uint32_t n = uint32_t(b.patches.size()), S = b.patches.samplesPerPatch;
  ASSERT_GT(S, 1u);
  SparseMatrix& Fs = b.senderFormFactors;
  Fs.rows = n;
  Fs.cols = uint64_t(n) * S;
  Fs.rowStart.push_back(0);
  const SparseMatrix& F = b.formFactors;
  for (uint32_t i = 0; i < n; ++i) {
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) {
      const float quarter = 0.25f * F.value[k];
      Fs.column.push_back(F.column[k] * S);
      Fs.value.push_back(quarter);
      Fs.column.push_back(F.column[k] * S + S - 1);
      Fs.value.push_back(F.value[k] - quarter);
    }
    Fs.rowStart.push_back(Fs.value.size());
  }
  ASSERT_FALSE(Fs.value.empty());
  const fs::path file = dir_ / "senders.bounce-bake";
  writeBakeFile(file, b);
  BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  expectSameBake(b, *r.bake);
  BakeParams p = b.params;
  p.senderSamples = false;
  r = readBakeFile(file, b.sceneHash, p);
  EXPECT_EQ(r.state, BakeFileState::Stale) << r.message;
  EXPECT_NE(r.message.find("made for sender samples on, off asked"), std::string::npos) << r.message;
  Bake wrongSum = b;
  wrongSum.senderFormFactors.value[0] *= 2;
  try {
    writeBakeFile(dir_ / "bad.bounce-bake", wrongSum);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not add up to F's entry"), std::string::npos) << e.what();
  }
  Bake missing = b;
  missing.senderFormFactors = {};
  EXPECT_THROW(writeBakeFile(dir_ / "bad.bounce-bake", missing), Error);
  Bake unused = b;
  unused.params.senderSamples = false;
  EXPECT_THROW(writeBakeFile(dir_ / "bad.bounce-bake", unused), Error);
}

TEST_F(BakeFileTest, AnotherFormatVersionIsStale) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "version.bounce-bake";
  writeBakeFile(file, b);
  std::vector<uint8_t> bytes = readBytes(file);
  put<uint32_t>(bytes, 8, kBakeFileVersion + 1);
  reseal(bytes);
  writeBytes(file, bytes);
  const BakeFileResult r = readBakeFile(file, b.sceneHash, b.params);
  EXPECT_EQ(r.state, BakeFileState::Stale) << r.message;
  EXPECT_EQ(r.message, file.string() + ": stale (bake file format version " + std::to_string(kBakeFileVersion + 1) +
                           ", this build reads version " + std::to_string(kBakeFileVersion) + ")");
}

TEST_F(BakeFileTest, NotABakeFile) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "scene.gltf";
  writeBytes(file, std::vector<uint8_t>(200, 'x'));
  expectCorrupt(file, b, "not a bounce bake file");
  expectCorrupt(dir_, b, "a directory");
}

TEST_F(BakeFileTest, FailedWritesLeaveNothingBehind) {
  const Bake b = syntheticBake(Compression::Block16);
  // No such folder: the temporary cannot be created.
  const fs::path nowhere = dir_ / "no-such-folder" / "x.bounce-bake";
  try {
    writeBakeFile(nowhere, b);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(nowhere.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(nowhere.parent_path()));

  // The rename fails (a folder is in the way): the temporary is removed, the folder untouched.
  const fs::path blocked = dir_ / "blocked.bounce-bake";
  fs::create_directories(blocked / "inside");
  EXPECT_THROW(writeBakeFile(blocked, b), Error);
  EXPECT_FALSE(fs::exists(blocked.string() + ".tmp"));
  EXPECT_TRUE(fs::is_directory(blocked / "inside"));

  // The disk fills up mid-write (the temporary is a link to /dev/full): an existing good
  // file stays as it was, and no temporary is left.
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full to simulate a full disk";
  const fs::path file = dir_ / "full.bounce-bake";
  const Bake small = syntheticBake(Compression::Block16, 20);
  writeBakeFile(file, small);
  fs::create_symlink("/dev/full", file.string() + ".tmp");
  try {
    writeBakeFile(file, b);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string() + ": cannot write"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(file.string() + ".tmp")));
  const BakeFileResult r = readBakeFile(file, small.sceneHash, small.params);
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  EXPECT_EQ(r.bake->patches.size(), 20u);
}

TEST_F(BakeFileTest, RefusesToWriteAnInconsistentBake) {
  const fs::path file = dir_ / "refused.bounce-bake";
  Bake b = syntheticBake(Compression::Block16);
  b.patches.vertexWeights[5].patch[2] = uint32_t(b.patches.size());
  EXPECT_THROW(writeBakeFile(file, b), Error);
  b = syntheticBake(Compression::Block16);
  b.matrix.blockData.pop_back();
  EXPECT_THROW(writeBakeFile(file, b), Error);
  b = syntheticBake(Compression::None);
  b.dense.channel[1][3] = NAN;
  EXPECT_THROW(writeBakeFile(file, b), Error);
  b = syntheticBake(Compression::Block8);
  b.matrix = syntheticBake(Compression::Block16).matrix;  // 16x16 blocks in a block8 bake
  EXPECT_THROW(writeBakeFile(file, b), Error);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
}

TEST(BakeChecksum, EverySingleBitAndLengthCounts) {
  std::vector<uint8_t> data(203);
  for (size_t i = 0; i < data.size(); ++i) data[i] = uint8_t(i * 37 + 11);
  const uint64_t base = bakeChecksum(data.data(), data.size());
  std::vector<uint64_t> seen{base};
  for (size_t i = 0; i < data.size(); ++i)
    for (int bit = 0; bit < 8; ++bit) {
      data[i] ^= uint8_t(1 << bit);
      seen.push_back(bakeChecksum(data.data(), data.size()));
      data[i] ^= uint8_t(1 << bit);
    }
  // Zero runs of every length differ (the length is part of the sum).
  const std::vector<uint8_t> zeros(100, 0);
  for (size_t n = 0; n <= zeros.size(); ++n) seen.push_back(bakeChecksum(zeros.data(), n));
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end());
  EXPECT_EQ(bakeChecksum(data.data(), data.size()), base);
}

TEST(BakeChecksum, FastEnoughForLargeMatrices) {
  std::vector<uint8_t> data(size_t(64) << 20, 0x5a);
  const auto start = std::chrono::steady_clock::now();
  const uint64_t sum = bakeChecksum(data.data(), data.size());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("checksum of 64 MiB: %.1f ms (%.1f GB/s)\n", seconds * 1e3, data.size() / seconds * 1e-9);
  EXPECT_NE(sum, 0u);
  EXPECT_LT(seconds, 0.5);  // a 200 MB bake file: well under a second
}

// The whole bake of the Cornell Box, through the file and back, and what loadOrBake() says.
class CornellBakeTest : public BakeFileTest {
 protected:
  static BakeParams params() {
    BakeParams p;
    p.patches.targetCount = 256;
    p.formFactors.raysPerPatch = 256;
    p.bounces = kInfiniteBounces;
    p.compression = Compression::Block16;
    return p;
  }
};

TEST_F(CornellBakeTest, BakeWriteReadAndRenderMeshAgree) {
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  scene::Scene render;
  const auto start = std::chrono::steady_clock::now();
  const Bake b = bakeScene(source, params(), &render);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const uint64_t n = b.patches.size();
  std::printf("Cornell bake: %llu patches, %zu render triangles, %llu F non-zeros, %llu matrix bytes "
              "(dense %llu), %.2f s\n",
              (unsigned long long)n, render.triangleCount(), (unsigned long long)b.formFactors.nonZeros(),
              (unsigned long long)b.matrix.bytes(), (unsigned long long)(n * n * 12), seconds);
  EXPECT_EQ(b.sceneHash, scene::hashScene(source));
  EXPECT_GE(n, 256u * 6 / 10);  // patchSizeForCount() promises about 30 %
  EXPECT_LE(n, 256u * 15 / 10);
  EXPECT_EQ(b.patches.vertexWeights.size(), render.vertices.size());
  EXPECT_EQ(b.patches.trianglePatch.size(), render.triangleCount());
  EXPECT_EQ(b.matrix.n, n);
  EXPECT_EQ(b.matrix.blockSize, 16u);
  EXPECT_EQ(b.dense.n, 0u);  // freed once compressed
  EXPECT_GT(b.matrix.blockCount(), 0u);
  std::vector<std::string> stages;
  for (const auto& [name, t] : b.stageSeconds) {
    stages.push_back(name);
    EXPECT_GE(t, 0.0);
  }
  // "alias tables": issue 5's temporal radiosity (helper ht; engine/bake/alias_table.h).
  EXPECT_EQ(stages, (std::vector<std::string>{"patches", "form factors", "transport", "compression", "alias tables"}));

  const fs::path file = dir_ / "cornell.bounce-bake";
  writeBakeFile(file, b);
  const BakeFileResult r = readBakeFile(file, scene::hashScene(source), params());
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  expectSameBake(b, *r.bake);

  // The render mesh of the loaded bake is the one the bake was made on.
  const scene::Scene again = renderSceneFor(source, *r.bake);
  ASSERT_EQ(again.vertices.size(), render.vertices.size());
  EXPECT_EQ(again.indices, render.indices);
  for (size_t v = 0; v < render.vertices.size(); ++v) ASSERT_EQ(again.vertices[v].position, render.vertices[v].position);

  // A bake with another patch size does not fit this scene's render mesh.
  Bake other = *r.bake;
  other.patches.patchSize *= 0.5f;
  EXPECT_THROW(renderSceneFor(source, other), Error);
}

TEST_F(CornellBakeTest, LoadOrBakeSaysWhatItDid) {
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  const fs::path file = dir_ / "sub" / "cornell.bounce-bake";
  std::string log;
  scene::Scene render;
  const Bake first = loadOrBake(file, source, params(), &render, {}, &log);
  EXPECT_EQ(log, file.string() + ": not found, baking\nwrote " + file.string() + "\n");
  EXPECT_EQ(render.vertices.size(), first.patches.vertexWeights.size());

  log.clear();
  scene::Scene loadedRender;
  const Bake loaded = loadOrBake(file, source, params(), &loadedRender, {}, &log);
  EXPECT_EQ(log, file.string() + ": loaded\n");
  expectSameBake(first, loaded);
  EXPECT_EQ(loadedRender.indices, render.indices);

  log.clear();
  BakeParams fewer = params();
  fewer.formFactors.raysPerPatch = 64;
  const Bake rebaked = loadOrBake(file, source, fewer, nullptr, {}, &log);
  EXPECT_EQ(log, file.string() + ": stale (made for 256 rays per patch, 64 asked), rebaking\nwrote " + file.string() +
                     "\n");
  EXPECT_EQ(rebaked.params.formFactors.raysPerPatch, 64u);

  // Another scene (a wall of another colour): stale, rebaked.
  scene::Scene painted = source;
  painted.materials.front().meanAlbedo *= 0.5f;
  painted.materials.front().baseColorFactor *= 0.5f;
  log.clear();
  loadOrBake(file, painted, fewer, nullptr, {}, &log);
  EXPECT_NE(log.find(": stale (made for another scene: hash "), std::string::npos) << log;

  // Damaged: corrupt, rebaked; forced: rebaked although valid.
  std::vector<uint8_t> bytes = readBytes(file);
  bytes[bytes.size() - 20] ^= 0x10;
  writeBytes(file, bytes);
  log.clear();
  loadOrBake(file, painted, fewer, nullptr, {}, &log);
  EXPECT_EQ(log.rfind(file.string() + ": corrupt (payload checksum mismatch", 0), 0u) << log;
  EXPECT_NE(log.find("), rebaking\nwrote "), std::string::npos) << log;
  log.clear();
  loadOrBake(file, painted, fewer, nullptr, {}, &log, /*force=*/true);
  EXPECT_EQ(log, file.string() + ": rebaking (forced)\nwrote " + file.string() + "\n");

  // Cancelled: no file.
  std::atomic<bool> cancel{true};
  Progress progress;
  progress.cancel = &cancel;
  const fs::path none = dir_ / "cancelled.bounce-bake";
  EXPECT_THROW(loadOrBake(none, source, params(), nullptr, progress, &log), Cancelled);
  EXPECT_FALSE(fs::exists(none));
  EXPECT_FALSE(fs::exists(none.string() + ".tmp"));
}

}  // namespace
}  // namespace bounce::bake
