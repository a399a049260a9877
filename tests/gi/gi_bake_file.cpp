// The bake file: exact round trips of every section, and bakes made for another scene,
// other parameters or another format version reported as stale (naming the file).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/gi/bake_file_test.h"

namespace bounce::bake {
namespace {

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

}  // namespace
}  // namespace bounce::bake
