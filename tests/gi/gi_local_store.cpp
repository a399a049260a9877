// The patch store baked out of core on the Cornell Box: every patch, sample and row equals the
// global bake's (same options), in chunks of 64 patches; several threads reading random rows
// read what one thread reads; a cancelled or refused bake leaves no file.
#include <atomic>
#include <random>
#include <thread>

#include "engine/bake/progress.h"
#include "tests/gi/gi_local_store_test.h"

namespace bounce::local {
namespace {

void expectRow(const StoreRow& row, const bake::SparseMatrix& M, uint32_t r) {
  const uint64_t begin = M.rowStart[r], n = M.rowStart[r + 1] - begin;
  ASSERT_EQ(row.size(), n) << "row " << r;
  for (uint64_t k = 0; k < n; ++k) {
    EXPECT_EQ(row.columns[k], M.column[begin + k]) << "row " << r << " entry " << k;
    EXPECT_EQ(row.values[k], M.value[begin + k]) << "row " << r << " entry " << k;  // bit for bit
  }
}

TEST_F(StoreTest, CornellRoundTripEqualsTheGlobalBake) {
  const GlobalBake& g = cornellGlobal();
  StoreOpenResult r = openStore(cornellStore());
  ASSERT_EQ(r.state, StoreState::Ok) << r.message;
  const PatchStore& s = *r.store;
  const uint32_t N = uint32_t(g.patches.size()), S = g.patches.samplesPerPatch;
  ASSERT_GT(N, 4 * kTestPatchesPerChunk);  // several chunks, and a last one that is not full
  ASSERT_NE(N % kTestPatchesPerChunk, 0u);
  EXPECT_EQ(s.patchCount(), N);
  EXPECT_EQ(s.samplesPerPatch(), S);
  EXPECT_EQ(s.patchesPerChunk(), kTestPatchesPerChunk);
  EXPECT_EQ(s.chunkCount(), (N + kTestPatchesPerChunk - 1) / kTestPatchesPerChunk);
  EXPECT_EQ(s.patchSize(), g.patches.patchSize);
  EXPECT_EQ(s.sceneHash(), g.sceneHash);
  EXPECT_EQ(s.formFactorNonZeros(), g.formFactors.nonZeros());
  EXPECT_EQ(s.senderNonZeros(), g.sender.nonZeros());
  EXPECT_EQ(s.fileBytes(), fs::file_size(cornellStore()));
  ASSERT_EQ(s.summaries().size(), N);
  for (uint32_t i = 0; i < N; ++i) {
    const bake::Patch &want = g.patches.patches[i], got = s.patch(i);
    EXPECT_EQ(got.centre, want.centre) << i;
    EXPECT_EQ(got.area, want.area) << i;
    EXPECT_EQ(got.normal, want.normal) << i;
    EXPECT_EQ(got.albedo, want.albedo) << i;
    EXPECT_EQ(got.emission, want.emission) << i;
    EXPECT_EQ(got.material, want.material) << i;
    EXPECT_EQ(s.summaries()[i].centre, want.centre) << i;
    EXPECT_EQ(s.summaries()[i].albedo, want.albedo) << i;
    const auto samples = s.samples(i);
    ASSERT_EQ(samples.size(), S);
    for (uint32_t k = 0; k < S; ++k) {
      EXPECT_EQ(samples[k].position, g.patches.samples[size_t(i) * S + k].position) << i;
      EXPECT_EQ(samples[k].normal, g.patches.samples[size_t(i) * S + k].normal) << i;
    }
    expectRow(s.formFactorRow(i), g.formFactors, i);
    expectRow(s.senderRow(i), g.sender, i);
  }
  const auto weights = s.vertexWeights();
  ASSERT_EQ(weights.size(), g.patches.vertexWeights.size());
  for (size_t v = 0; v < weights.size(); ++v)
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(weights[v].patch[k], g.patches.vertexWeights[v].patch[k]);
      EXPECT_EQ(weights[v].weight[k], g.patches.vertexWeights[v].weight[k]);
    }
  EXPECT_EQ(s.checkAll(), "");
}

TEST_F(StoreTest, RenderMeshFitIsChecked) {
  const GlobalBake& g = cornellGlobal();
  StoreOpenResult r = openStore(cornellStore());
  ASSERT_EQ(r.state, StoreState::Ok) << r.message;
  EXPECT_EQ(r.store->renderVertexCount(), g.render.vertices.size());
  EXPECT_EQ(r.store->renderTriangleCount(), g.render.triangleCount());
  EXPECT_EQ(r.store->renderMeshMismatch(g.render), "");
  const scene::Scene render = r.store->renderSceneFor(g.source);
  EXPECT_EQ(render.vertices.size(), g.render.vertices.size());
  const scene::Scene other = bake::refineScene(g.source, 0.5f * g.patches.patchSize);
  ASSERT_NE(other.vertices.size(), g.render.vertices.size());
  EXPECT_NE(r.store->renderMeshMismatch(other).find("vertices"), std::string::npos);
}

TEST_F(StoreTest, StatsDescribeTheFile) {
  const GlobalBake& g = cornellGlobal();
  StoreBakeOptions o;
  o.patchesPerChunk = 256;
  o.jobs = 1;
  const fs::path file = dir_ / "stats.bounce-store";
  std::vector<std::string> stages;
  bake::Progress progress;
  progress.report = [&](const std::string& stage, double) {
    if (stages.empty() || stages.back() != stage) stages.push_back(stage);
  };
  const StoreBakeStats st = bakeStore(g.source, cornellParams(), file, o, progress);
  EXPECT_EQ(st.patches, g.patches.size());
  EXPECT_EQ(st.chunks, (st.patches + 255) / 256);
  EXPECT_EQ(st.formFactorNonZeros, g.formFactors.nonZeros());
  EXPECT_EQ(st.senderNonZeros, g.sender.nonZeros());
  EXPECT_EQ(st.bytes, fs::file_size(file));
  EXPECT_EQ(st.rays, uint64_t(st.patches) * cornellParams().formFactors.raysPerPatch);
  const bake::FormFactorStats want = bake::formFactorStats(g.formFactors, g.patches);
  EXPECT_NEAR(st.rowSumMin, want.rowSumMin, 1e-12);
  EXPECT_NEAR(st.rowSumMean, want.rowSumMean, 1e-12);
  EXPECT_NEAR(st.rowSumMax, want.rowSumMax, 1e-12);
  ASSERT_EQ(st.stageSeconds.size(), 3u);
  EXPECT_EQ(st.stageSeconds[1].first, "form factors");
  EXPECT_NE(std::find(stages.begin(), stages.end(), "form factors"), stages.end());
  // Another chunk size and one thread: the same rows.
  StoreOpenResult r = openStore(file);
  ASSERT_EQ(r.state, StoreState::Ok) << r.message;
  for (uint32_t i = 0; i < r.store->patchCount(); i += 7) expectRow(r.store->formFactorRow(i), g.formFactors, i);
}

TEST_F(StoreTest, ConcurrentReadersReadWhatOneReads) {
  const GlobalBake& g = cornellGlobal();
  StoreOpenResult r = openStore(cornellStore());  // fresh: the threads race for the first checks
  ASSERT_EQ(r.state, StoreState::Ok) << r.message;
  const PatchStore& s = *r.store;
  const uint32_t N = s.patchCount();
  // One thread's answer per (thread, read): a digest of the row.
  auto digest = [&](uint32_t i) {
    uint64_t h = 1469598103934665603ull;
    auto mix = [&](uint32_t w) { h = (h ^ w) * 1099511628211ull; };
    for (const StoreRow& row : {s.formFactorRow(i), s.senderRow(i)})
      for (size_t k = 0; k < row.size(); ++k) {
        mix(row.columns[k]);
        uint32_t bits;
        std::memcpy(&bits, &row.values[k], 4);
        mix(bits);
      }
    for (const bake::PatchSample& p : s.samples(i)) mix(uint32_t(p.position.x * 1e3f));
    mix(s.patch(i).material);
    return h;
  };
  constexpr int kThreads = 8, kReads = 3000;
  std::vector<std::vector<uint32_t>> picks(kThreads);
  std::vector<std::vector<uint64_t>> seen(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    std::mt19937 rng(100 + t);
    for (int k = 0; k < kReads; ++k) picks[t].push_back(rng() % N);
    threads.emplace_back([&, t] {
      for (uint32_t i : picks[t]) seen[t].push_back(digest(i));
    });
  }
  for (std::thread& t : threads) t.join();
  // The same reads on one thread, from a store opened anew, and the global bake's rows.
  StoreOpenResult again = openStore(cornellStore());
  ASSERT_EQ(again.state, StoreState::Ok);
  for (int t = 0; t < kThreads; ++t) {
    ASSERT_EQ(seen[t].size(), size_t(kReads));
    for (int k = 0; k < kReads; ++k) EXPECT_EQ(seen[t][k], digest(picks[t][k])) << "thread " << t << " read " << k;
  }
  for (uint32_t i = 0; i < N; i += 13) expectRow(again.store->formFactorRow(i), g.formFactors, i);
}

TEST_F(StoreTest, ACancelledBakeLeavesNoFile) {
  const GlobalBake& g = cornellGlobal();
  StoreBakeOptions o;
  o.patchesPerChunk = 16;
  for (bool existing : {false, true}) {
    SCOPED_TRACE(existing ? "over an existing store" : "no file before");
    const fs::path file = dir_ / "cancelled.bounce-store";
    std::vector<uint8_t> before;
    if (existing) {
      fs::copy_file(cornellStore(), file, fs::copy_options::overwrite_existing);
      before = readBytes(file);
    }
    std::atomic<bool> cancel{false};
    bool sawTemporary = false;
    bake::Progress progress;
    progress.cancel = &cancel;
    progress.report = [&](const std::string& stage, double fraction) {
      if (stage == "form factors" && fraction > 0.25) {
        sawTemporary = sawTemporary || fs::exists(file.string() + ".tmp");
        cancel = true;  // a few chunks are written by now
      }
    };
    EXPECT_THROW(bakeStore(g.source, cornellParams(), file, o, progress), bake::Cancelled);
    EXPECT_TRUE(sawTemporary);  // the chunks were on disk while the bake ran
    EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
    EXPECT_EQ(fs::exists(file), existing);
    if (existing) {
      EXPECT_EQ(readBytes(file), before);
    }
  }
}

TEST_F(StoreTest, BadOptionsAreRefusedWithoutAFile) {
  const GlobalBake& g = cornellGlobal();
  const fs::path file = dir_ / "refused.bounce-store";
  auto expectError = [&](const StoreParams& p, const StoreBakeOptions& o, const std::string& what) {
    try {
      bakeStore(g.source, p, file, o);
      ADD_FAILURE() << "no error for " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(file));
    EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  };
  StoreBakeOptions o;
  o.patchesPerChunk = 48;
  expectError(cornellParams(), o, "48 patches per chunk is not a power of two");
  o.patchesPerChunk = 0;
  expectError(cornellParams(), o, "0 patches per chunk");
  StoreParams p = cornellParams();
  p.formFactors.raysPerPatch = 8;
  expectError(p, {}, "8 rays per patch is outside 16..1048576");
  p = cornellParams();
  p.patches.samplesPerPatch = 65;
  expectError(p, {}, "65");
  p = cornellParams();
  p.patches.targetCount = 0;
  expectError(p, {}, "0");
  try {  // a folder that does not exist: the path is named, nothing is created
    bakeStore(g.source, cornellParams(), dir_ / "no-such-folder" / "x.bounce-store");
    ADD_FAILURE() << "no error for a missing folder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-folder/x.bounce-store: cannot create"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "no-such-folder"));
}

}  // namespace
}  // namespace bounce::local
