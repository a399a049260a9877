// The local streamer (engine/local/local_streamer.h): its published operator is the exact
// operator of its set; the frame thread's calls return while the worker is stuck in an
// update; a failing row read is reported and the last good operator stays published.
#include <gtest/gtest.h>

#include <chrono>
#include <future>

#include "engine/bake/form_factors.h"
#include "engine/bake/patches.h"
#include "engine/error.h"
#include "engine/local/local_streamer.h"
#include "engine/scene/scene.h"

using namespace bounce;

namespace {

struct Scene {
  bake::SparseMatrix F;
  std::vector<glm::vec3> albedo;
  std::vector<local::PatchSite> sites;
};

const Scene& cornell() {
  static const Scene s = [] {
    Scene r;
    const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
    const float size = bake::patchSizeForCount(source, 300);
    const scene::Scene render = bake::refineScene(source, size);
    const bake::PatchSet patches = bake::buildPatches(render, size, bake::PatchOptions{});
    bake::FormFactorOptions fo;
    fo.raysPerPatch = 256;
    r.F = bake::computeFormFactors(render, patches, fo);
    for (const bake::Patch& p : patches.patches) {
      r.albedo.push_back(p.albedo);
      r.sites.push_back({p.centre, p.area});
    }
    return r;
  }();
  return s;
}

local::RowView rowOf(const bake::SparseMatrix& F, uint32_t p) {
  const size_t a = F.rowStart[p], b = F.rowStart[p + 1];
  return {{F.column.data() + a, b - a}, {F.value.data() + a, b - a}};
}

local::StreamerOptions options(uint32_t budget, uint32_t maxSwaps) {
  local::StreamerOptions o;
  o.set.budget = budget;
  o.set.maxSwaps = maxSwaps;
  return o;
}

const local::Viewer kViewer{glm::vec3(100, 100, 100), {1, 0, 1}};

}  // namespace

TEST(LocalStreamer, PublishesTheExactOperatorOfItsSet) {
  const Scene& s = cornell();
  local::LocalStreamer streamer(s.sites, s.albedo, [&](uint32_t p) { return rowOf(s.F, p); }, options(120, 16));
  EXPECT_EQ(streamer.latest(0), nullptr);
  streamer.setViewer(kViewer);
  streamer.waitUntilIdle();
  ASSERT_FALSE(streamer.error()) << *streamer.error();
  const std::shared_ptr<const local::LocalSnapshot> snap = streamer.latest(0);
  ASSERT_NE(snap, nullptr);
  EXPECT_EQ(snap->updates, (120u + 15) / 16);  // filled 16 patches an update
  EXPECT_EQ(snap->version, snap->updates);
  // The same members added at once, in the same slots: the same operator (fp32 of it).
  local::LocalMatrix direct(s.albedo, 120, [&](uint32_t p) { return rowOf(s.F, p); });
  local::SetChange all;
  for (uint32_t slot = 0; slot < 120; ++slot) all.entering.push_back(uint32_t(snap->patchInSlot[slot]));
  direct.apply(all);
  for (uint32_t slot = 0; slot < 120; ++slot) ASSERT_EQ(direct.slotOf(snap->patchInSlot[slot]), int(slot));
  for (int c = 0; c < 3; ++c)
    for (size_t i = 0; i < snap->resolvent[c].size(); ++i)
      ASSERT_NEAR(snap->resolvent[c][i], direct.op().resolvent(c)[i], 1e-6 * (1 + std::abs(direct.op().resolvent(c)[i])))
          << "channel " << c << " entry " << i;
  EXPECT_EQ(streamer.latest(snap->version), nullptr);  // nothing newer
  const local::LocalStreamer::Check check = streamer.check();
  EXPECT_EQ(check.size, 120u);
  EXPECT_LT(check.drift, 1e-10);
  EXPECT_GT(check.refreshSeconds, 0.0);
  // The viewer moves to the other corner: new versions, members change.
  streamer.setViewer({glm::vec3(450, 450, 500), {-1, 0, -1}});
  streamer.waitUntilIdle();
  const auto moved = streamer.latest(snap->version);
  ASSERT_NE(moved, nullptr);
  EXPECT_NE(moved->patchInSlot, snap->patchInSlot);
}

// The worker is held inside a row read; setViewer() and latest() still return at once.
TEST(LocalStreamer, TheFrameThreadNeverWaitsForTheWorker) {
  const Scene& s = cornell();
  std::promise<void> gate;
  std::shared_future<void> open = gate.get_future().share();
  std::atomic<bool> inside{false};
  local::LocalStreamer streamer(
      s.sites, s.albedo,
      [&](uint32_t p) {
        inside = true;
        open.wait();
        return rowOf(s.F, p);
      },
      options(60, 60));
  streamer.setViewer(kViewer);
  while (!inside) std::this_thread::yield();
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < 100; ++k) {
    streamer.setViewer(kViewer);
    EXPECT_EQ(streamer.latest(0), nullptr);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  gate.set_value();
  streamer.waitUntilIdle();
  EXPECT_NE(streamer.latest(0), nullptr);
  EXPECT_LT(seconds, 1.0);  // they did not wait for the held update (which waits forever)
}

TEST(LocalStreamer, AFailingRowReadIsReportedAndTheLastGoodOperatorStays) {
  const Scene& s = cornell();
  std::atomic<bool> fail{false};
  local::LocalStreamer streamer(
      s.sites, s.albedo,
      [&](uint32_t p) {
        if (fail) throw Error("scene.bounce-store: chunk 3 (patches 768..1023): checksum mismatch");
        return rowOf(s.F, p);
      },
      options(60, 60));
  streamer.setViewer(kViewer);
  streamer.waitUntilIdle();
  const auto good = streamer.latest(0);
  ASSERT_NE(good, nullptr);
  fail = true;
  streamer.setViewer({glm::vec3(450, 450, 500), {-1, 0, -1}});
  streamer.waitUntilIdle();
  ASSERT_TRUE(streamer.error());
  EXPECT_NE(streamer.error()->find("chunk 3 (patches 768..1023): checksum mismatch"), std::string::npos);
  EXPECT_EQ(streamer.latest(0), good);
}

TEST(LocalStreamer, BadOptionsAreNamed) {
  const Scene& s = cornell();
  auto rows = [&](uint32_t p) { return rowOf(s.F, p); };
  EXPECT_THROW(local::LocalStreamer(s.sites, s.albedo, rows, options(0, 4)), Error);
  EXPECT_THROW(local::LocalStreamer(s.sites, s.albedo, rows, options(uint32_t(s.sites.size()) + 1, 4)), Error);
  local::StreamerOptions o = options(10, 4);
  o.driftBound = 0;
  EXPECT_THROW(local::LocalStreamer(s.sites, s.albedo, rows, o), Error);
}
