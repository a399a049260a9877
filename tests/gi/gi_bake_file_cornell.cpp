// The whole bake of the Cornell Box through the bake file, and what loadOrBake() says.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>

#include "engine/bake/bake_scene.h"
#include "engine/scene/scene.h"
#include "tests/gi/bake_file_test.h"

namespace bounce::bake {
namespace {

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
  // "alias tables": temporal radiosity's sampling tables (docs/radiosity.md; engine/bake/alias_table.h).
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
  for (size_t v = 0; v < render.vertices.size(); ++v)
    ASSERT_EQ(again.vertices[v].position, render.vertices[v].position);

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
