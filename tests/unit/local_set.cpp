// The local set (engine/local/local_set.h) without a GPU: it holds the patches nearest the
// viewer (more of them ahead than behind), fills and follows the viewer maxSwaps at a time,
// does not thrash at its boundary, takes in a far patch that carries much light, and names
// bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/error.h"
#include "engine/local/local_set.h"

using namespace bounce;
using local::LocalSet;
using local::LocalSetOptions;
using local::PatchSite;
using local::Viewer;

namespace {

// n unit patches on the x axis at x = 0, 1, 2, ...
std::vector<PatchSite> line(uint32_t n) {
  std::vector<PatchSite> s(n);
  for (uint32_t i = 0; i < n; ++i) s[i] = {glm::vec3(float(i), 0, 0), 1.0f};
  return s;
}

Viewer at(float x, glm::vec3 forward = {1, 0, 0}) { return {glm::vec3(x, 0, 1), forward}; }

LocalSetOptions options(uint32_t budget, uint32_t maxSwaps, float hysteresis = 0.25f) {
  LocalSetOptions o;
  o.budget = budget;
  o.maxSwaps = maxSwaps;
  o.hysteresis = hysteresis;
  return o;
}

}  // namespace

TEST(LocalSet, HoldsThePatchesNearestTheViewerMoreAheadThanBehind) {
  LocalSet set(line(1000), options(100, 1000));
  const local::SetChange c = set.update(at(500));
  EXPECT_EQ(c.entering.size(), 100u);
  EXPECT_TRUE(c.leaving.empty());
  EXPECT_EQ(set.size(), 100u);
  EXPECT_TRUE(set.contains(500));
  EXPECT_TRUE(set.contains(530) && set.contains(470));
  EXPECT_FALSE(set.contains(0) || set.contains(999));
  uint32_t ahead = 0;
  for (uint32_t p : set.members()) ahead += p > 500;
  EXPECT_GT(ahead, 55u);  // view weight: in front counts up to twice
  EXPECT_TRUE(std::is_sorted(set.members().begin(), set.members().end()));
}

TEST(LocalSet, FillsAndFollowsTheViewerMaxSwapsAtATime) {
  LocalSet set(line(1000), options(100, 16));
  for (int step = 0; step < 7; ++step) {
    const local::SetChange c = set.update(at(200));
    EXPECT_LE(c.entering.size(), 16u);
    EXPECT_TRUE(c.leaving.empty());
  }
  EXPECT_EQ(set.size(), 100u);
  EXPECT_TRUE(set.update(at(200)).empty());  // settled
  // Walking along x by one patch a step: each step swaps a few patches, never more than 16,
  // and the patch 40 ahead of the viewer is in the set within 4 steps of coming that close.
  int firstMissing = -1;
  for (int step = 1; step <= 300; ++step) {
    const float x = 200.0f + float(step);
    const local::SetChange c = set.update(at(x));
    EXPECT_LE(c.entering.size(), 16u);
    EXPECT_EQ(c.entering.size(), c.leaving.size());
    EXPECT_EQ(set.size(), 100u);
    if (step > 4 && !set.contains(uint32_t(x) + 40 - 4) && firstMissing < 0) firstMissing = step;
  }
  EXPECT_EQ(firstMissing, -1) << "a patch 36-40 ahead was missing at step " << firstMissing;
  EXPECT_FALSE(set.contains(200));
}

TEST(LocalSet, HysteresisKeepsTheBoundaryFromThrashing) {
  // The viewer sways by a tenth of a patch about patch 200, where the 50th place is a tie
  // between patches 175 and 225: with hysteresis nothing changes after the set settles,
  // without it the two swap back and forth.
  auto swapsWhileSwaying = [](float hysteresis) {
    LocalSet set(line(400), options(50, 400, hysteresis));
    set.update(at(200.0f, {0, 0, -1}));
    size_t swaps = 0;
    for (int step = 0; step < 40; ++step)
      swaps += set.update(at(200.0f + (step % 2 ? 0.1f : -0.1f), {0, 0, -1})).entering.size();
    return swaps;
  };
  EXPECT_EQ(swapsWhileSwaying(0.25f), 0u);
  EXPECT_GT(swapsWhileSwaying(0.0f), 10u);
}

TEST(LocalSet, AFarPatchThatCarriesMuchLightComesIn) {
  LocalSet dark(line(1000), options(100, 1000)), lit(line(1000), options(100, 1000));
  std::vector<float> light(1000, 1.0f);
  light[900] = 2e5f;  // a window in the sun, far down the line
  dark.update(at(500), {});
  lit.update(at(500), light);
  EXPECT_FALSE(dark.contains(900));
  EXPECT_TRUE(lit.contains(900));
}

TEST(LocalSet, BadInputIsNamed) {
  auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message([] { LocalSet(line(10), options(0, 4)); }),
            "local set: a budget of 0 patches for a scene of 10 (use 1..10)");
  EXPECT_EQ(message([] { LocalSet(line(10), options(11, 4)); }),
            "local set: a budget of 11 patches for a scene of 10 (use 1..10)");
  EXPECT_EQ(message([] { LocalSet(line(10), options(5, 0)); }),
            "local set: maxSwaps of 0 (the set could never change)");
  EXPECT_EQ(message([] { LocalSet(line(10), options(5, 4, NAN)); }),
            "local set: hysteresis and weights must be finite and >= 0");
  EXPECT_EQ(message([] { LocalSet({}, options(5, 4)); }), "local set: the scene has no patches");
  LocalSet set(line(10), options(5, 4));
  EXPECT_EQ(message([&] { set.update(at(0), std::vector<float>(3, 1.0f)); }),
            "local set: light for 3 patches, the scene has 10");
}
