// The local operator (engine/local/local_operator.h): bordered updates and downdates of the
// resolvent R = (I - diag(rho) F)^-1 against an independent inverse of the same set, on random
// systems, on the Cornell Box's form factors and on a streamed furnace; many random operations
// at albedo 0.999; bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <chrono>
#include <cstdlib>
#include <random>

#include <lapacke.h>

#include "engine/bake/form_factors.h"
#include "engine/bake/patches.h"
#include "engine/bake/reference.h"
#include "engine/error.h"
#include "engine/local/local_operator.h"
#include "engine/scene/scene.h"
#include "tests/support/furnace_box.h"

using namespace bounce;
using local::Coupling;
using local::EnteringPatch;
using local::LocalOperator;

namespace {

// A scene of n patches: F (n x n, dense for the tests' own inverse), albedo; which slot each
// patch holds (-1: outside the set).
struct System {
  uint32_t n = 0;
  std::vector<float> F;  // row-major
  std::vector<glm::vec3> albedo;
  std::vector<int> slotOf;
  std::vector<int> patchIn;  // slot -> patch, -1 free

  float f(uint32_t i, uint32_t j) const { return F[size_t(i) * n + j]; }
};

// Random sparse rows (about `perRow` entries each) with row sums in [0.5, 0.95], or exactly 1
// (closed); albedo in [minAlbedo, maxAlbedo) per channel.
System randomSystem(uint32_t n, uint32_t capacity, uint32_t perRow, double maxAlbedo, uint32_t seed,
                    bool closed = false, double minAlbedo = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  System s;
  s.n = n;
  s.F.assign(size_t(n) * n, 0.0f);
  for (uint32_t i = 0; i < n; ++i) {
    float sum = 0;
    for (uint32_t e = 0; e < perRow; ++e) {
      const uint32_t j = rng() % n;
      const float v = u(rng);
      s.F[size_t(i) * n + j] += v;
      sum += v;
    }
    const float target = closed ? 1.0f : 0.5f + 0.45f * u(rng);
    for (uint32_t j = 0; j < n; ++j) s.F[size_t(i) * n + j] *= target / sum;
  }
  for (uint32_t i = 0; i < n; ++i)
    s.albedo.push_back(float(minAlbedo) + glm::vec3(u(rng), u(rng), u(rng)) * float(maxAlbedo - minAlbedo));
  s.slotOf.assign(n, -1);
  s.patchIn.assign(capacity, -1);
  return s;
}

// Patch p entering `slot`, its row and column over the patches in the set and entering with it.
EnteringPatch entering(const System& s, uint32_t p, uint32_t slot, const std::vector<int>& slotAfter) {
  EnteringPatch e;
  e.slot = slot;
  e.albedo = s.albedo[p];
  for (uint32_t j = 0; j < s.n; ++j) {
    if (slotAfter[j] >= 0 && s.f(p, j) != 0) e.row.push_back({uint32_t(slotAfter[j]), s.f(p, j)});
    // Columns from the patches already in the set (not the entering ones: their rows hold it).
    if (s.slotOf[j] >= 0 && s.f(j, p) != 0) e.column.push_back({uint32_t(s.slotOf[j]), s.f(j, p)});
  }
  return e;
}

// Adds `patches` in one update, each into the lowest free slot.
void addPatches(System& s, LocalOperator& op, const std::vector<uint32_t>& patches) {
  std::vector<int> after = s.slotOf;
  std::vector<uint32_t> slots;
  uint32_t next = 0;
  for (uint32_t p : patches) {
    while (s.patchIn[next] >= 0 || std::find(slots.begin(), slots.end(), next) != slots.end()) ++next;
    slots.push_back(next);
    after[p] = int(next);
  }
  std::vector<EnteringPatch> in;
  for (size_t k = 0; k < patches.size(); ++k) in.push_back(entering(s, patches[k], slots[k], after));
  op.add(in);
  for (size_t k = 0; k < patches.size(); ++k) {
    s.slotOf[patches[k]] = int(slots[k]);
    s.patchIn[slots[k]] = int(patches[k]);
  }
}

void removePatches(System& s, LocalOperator& op, const std::vector<uint32_t>& patches) {
  std::vector<uint32_t> slots;
  for (uint32_t p : patches) slots.push_back(uint32_t(s.slotOf[p]));
  op.remove(slots);
  for (uint32_t p : patches) {
    s.patchIn[s.slotOf[p]] = -1;
    s.slotOf[p] = -1;
  }
}

// (I - X)^-1 of the patches in the set, in slot space (free slots identity), built here
// independently of the operator: dense, from System's F.
std::vector<double> expectedResolvent(const System& s, uint32_t capacity, int c) {
  const size_t C = capacity;
  std::vector<double> m(C * C, 0.0);
  for (size_t i = 0; i < C; ++i) m[i * C + i] = 1.0;
  for (uint32_t i = 0; i < s.n; ++i)
    for (uint32_t j = 0; j < s.n; ++j)
      if (s.slotOf[i] >= 0 && s.slotOf[j] >= 0)
        m[size_t(s.slotOf[i]) * C + s.slotOf[j]] -= double(s.albedo[i][c]) * s.f(i, j);
  std::vector<lapack_int> pivot(C);
  EXPECT_EQ(LAPACKE_dgetrf(LAPACK_ROW_MAJOR, int(C), int(C), m.data(), int(C), pivot.data()), 0);
  EXPECT_EQ(LAPACKE_dgetri(LAPACK_ROW_MAJOR, int(C), m.data(), int(C), pivot.data()), 0);
  return m;
}

// Largest per-row relative L1 difference of the operator's R against the independent inverse.
double worstRowError(const System& s, const LocalOperator& op) {
  const size_t C = op.capacity();
  double worst = 0;
  for (int c = 0; c < 3; ++c) {
    const std::vector<double> want = expectedResolvent(s, op.capacity(), c);
    const std::vector<double>& got = op.resolvent(c);
    for (size_t i = 0; i < C; ++i) {
      double diff = 0, norm = 0;
      for (size_t j = 0; j < C; ++j) {
        diff += std::abs(got[i * C + j] - want[i * C + j]);
        norm += std::abs(want[i * C + j]);
      }
      worst = std::max(worst, std::isfinite(diff) ? diff / norm : INFINITY);
    }
  }
  return worst;
}

std::vector<uint32_t> range(uint32_t first, uint32_t count) {
  std::vector<uint32_t> v(count);
  std::iota(v.begin(), v.end(), first);
  return v;
}

}  // namespace

TEST(LocalOperator, BorderedUpdatesEqualAFreshInverse) {
  System s = randomSystem(60, 64, 12, 0.95, 1);
  LocalOperator op(64);
  uint32_t next = 0;
  for (uint32_t k : {1u, 5u, 16u, 3u, 1u, 20u, 14u}) {
    addPatches(s, op, range(next, k));
    next += k;
    EXPECT_LT(worstRowError(s, op), 1e-12) << "after " << next << " patches";
  }
  EXPECT_EQ(op.size(), 60u);
  EXPECT_LT(op.drift(), 1e-12);
}

TEST(LocalOperator, DowndatesEqualAFreshInverse) {
  System s = randomSystem(60, 64, 12, 0.95, 2);
  LocalOperator op(64);
  addPatches(s, op, range(0, 60));
  std::mt19937 rng(7);
  for (uint32_t k : {1u, 7u, 2u, 16u}) {
    std::vector<uint32_t> in;
    for (uint32_t p = 0; p < s.n; ++p)
      if (s.slotOf[p] >= 0) in.push_back(p);
    std::shuffle(in.begin(), in.end(), rng);
    in.resize(k);
    removePatches(s, op, in);
    EXPECT_LT(worstRowError(s, op), 1e-12) << "after removing " << k;
  }
  EXPECT_EQ(op.size(), 60u - 26u);
}

TEST(LocalOperator, RemovalThenTheSameAdditionRestoresTheOperator) {
  System s = randomSystem(40, 40, 10, 0.99, 3);
  LocalOperator op(40);
  addPatches(s, op, range(0, 40));
  const std::vector<double> before = op.resolvent(1);
  const std::vector<uint32_t> some = {3, 17, 18, 31};
  std::vector<uint32_t> slots;
  for (uint32_t p : some) slots.push_back(uint32_t(s.slotOf[p]));
  removePatches(s, op, some);
  addPatches(s, op, some);  // back into the same (lowest free) slots
  for (size_t k = 0; k < some.size(); ++k) ASSERT_EQ(uint32_t(s.slotOf[some[k]]), slots[k]);
  const std::vector<double>& after = op.resolvent(1);
  double worst = 0;
  for (size_t i = 0; i < before.size(); ++i) worst = std::max(worst, std::abs(after[i] - before[i]));
  EXPECT_LT(worst, 1e-12);
}

TEST(LocalOperator, ABatchEqualsTheSamePatchesOneByOne) {
  System a = randomSystem(50, 50, 8, 0.9, 4), b = a;
  LocalOperator batch(50), single(50);
  addPatches(a, batch, range(0, 20));
  addPatches(b, single, range(0, 20));
  addPatches(a, batch, range(20, 30));
  for (uint32_t p = 20; p < 50; ++p) addPatches(b, single, {p});
  for (int c = 0; c < 3; ++c)
    for (size_t i = 0; i < batch.resolvent(c).size(); ++i)
      ASSERT_NEAR(batch.resolvent(c)[i], single.resolvent(c)[i], 1e-12) << "channel " << c << ", entry " << i;
}

// The whole Cornell Box in the local set: H = F R B0 equals the global infinite-bounce
// solution (the double-precision reference) within 1e-4 per patch.
TEST(LocalOperator, TheWholeCornellBoxEqualsTheGlobalTransport) {
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  const float size = bake::patchSizeForCount(source, 300);
  const scene::Scene render = bake::refineScene(source, size);
  bake::PatchOptions po;
  const bake::PatchSet patches = bake::buildPatches(render, size, po);
  bake::FormFactorOptions fo;
  fo.raysPerPatch = 512;
  const bake::SparseMatrix F = bake::computeFormFactors(render, patches, fo);
  const uint32_t n = F.rows;
  System s;
  s.n = n;
  s.F.assign(size_t(n) * n, 0.0f);
  for (uint32_t i = 0; i < n; ++i)
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) s.F[size_t(i) * n + F.column[k]] = F.value[k];
  for (const bake::Patch& p : patches.patches) s.albedo.push_back(p.albedo);
  s.slotOf.assign(n, -1);
  s.patchIn.assign(n, -1);
  LocalOperator op(n);
  for (uint32_t first = 0; first < n; first += 64) addPatches(s, op, range(first, std::min(64u, n - first)));
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec3> b0(n);
  for (glm::vec3& v : b0) v = glm::vec3(u(rng), u(rng), u(rng));
  std::vector<glm::dvec3> slotB0(n);
  for (uint32_t p = 0; p < n; ++p) slotB0[s.slotOf[p]] = glm::dvec3(b0[p]);
  const std::vector<glm::dvec3> h = op.irradiance(slotB0);
  const std::vector<glm::dvec3> want = bake::referenceIndirect(F, s.albedo, b0, bake::kInfiniteBounces);
  double worst = 0;
  for (uint32_t p = 0; p < n; ++p) {
    const glm::dvec3 d = h[s.slotOf[p]] - want[p];
    worst = std::max(worst, (std::abs(d.x) + std::abs(d.y) + std::abs(d.z)) /
                                (std::abs(want[p].x) + std::abs(want[p].y) + std::abs(want[p].z)));
  }
  std::printf("Cornell Box, %u patches: worst relative error of H %.2e\n", n, worst);
  EXPECT_LT(worst, 1e-4);
}

// A closed furnace box, its patches streamed in one by one in a shuffled order: every patch's
// radiosity ends at e / (1 - rho).
TEST(LocalOperator, AStreamedFurnaceEndsAtItsClosedForm) {
  const float rho = 0.9f, e = 1.0f;
  const scene::Scene box = test::furnaceBox(2.0f, rho, e);
  const float size = bake::patchSizeForCount(box, 96);
  const scene::Scene render = bake::refineScene(box, size);
  const bake::PatchSet patches = bake::buildPatches(render, size, bake::PatchOptions{});
  const bake::SparseMatrix F = bake::computeFormFactors(render, patches, bake::FormFactorOptions{});
  const uint32_t n = F.rows;
  System s;
  s.n = n;
  s.F.assign(size_t(n) * n, 0.0f);
  for (uint32_t i = 0; i < n; ++i)
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) s.F[size_t(i) * n + F.column[k]] = F.value[k];
  for (const bake::Patch& p : patches.patches) s.albedo.push_back(p.albedo);
  s.slotOf.assign(n, -1);
  s.patchIn.assign(n, -1);
  LocalOperator op(n);
  std::vector<uint32_t> order = range(0, n);
  std::shuffle(order.begin(), order.end(), std::mt19937(9));
  for (uint32_t p : order) addPatches(s, op, {p});
  const std::vector<glm::dvec3> B = op.radiosity(std::vector<glm::dvec3>(n, glm::dvec3(e)));
  double worst = 0;
  for (const glm::dvec3& b : B) worst = std::max(worst, std::abs(b.x / (e / (1 - rho)) - 1));
  std::printf("furnace, %u patches streamed one by one: worst relative error %.2e\n", n, worst);
  EXPECT_LT(worst, 1e-4);
}

// 10,000 random additions and removals of 1..8 patches, closed rows (sum 1) and albedo 0.99 to
// 0.999, so I - X is nearly singular when the set holds most of the 100 patches: the operator
// stays within 1e-4 of a fresh inverse, finite everywhere.
TEST(LocalOperator, TenThousandRandomOperationsStayExact) {
  System s = randomSystem(100, 96, 10, 0.999, 6, true, 0.99);  // spectral radius up to 0.999
  LocalOperator op(96);
  std::mt19937 rng(11);
  for (int step = 0; step < 10000; ++step) {
    const uint32_t k = 1 + rng() % 8;
    std::vector<uint32_t> in, out;
    for (uint32_t p = 0; p < s.n; ++p) (s.slotOf[p] >= 0 ? in : out).push_back(p);
    const bool add = in.size() + k <= op.capacity() && (in.size() < k || rng() % 2 == 0);
    std::vector<uint32_t>& pool = add ? out : in;
    std::shuffle(pool.begin(), pool.end(), rng);
    pool.resize(k);
    if (add) addPatches(s, op, pool);
    else removePatches(s, op, pool);
  }
  for (int c = 0; c < 3; ++c)
    for (double v : op.resolvent(c)) ASSERT_TRUE(std::isfinite(v));
  const double worst = worstRowError(s, op), drift = op.drift();
  std::printf("10000 operations, %u patches in 96 slots: against a fresh inverse %.2e (drift %.2e)\n", op.size(),
              worst, drift);
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(drift, 1e-4);
  op.refresh();
  EXPECT_LT(worstRowError(s, op), 1e-12);
}

TEST(LocalOperator, BadInputIsNamedAndChangesNothing) {
  EXPECT_THROW(LocalOperator(0), Error);
  System s = randomSystem(8, 8, 4, 0.5, 8);
  LocalOperator op(8);
  addPatches(s, op, range(0, 4));
  const std::vector<double> before = op.resolvent(0);
  auto expectMessage = [&](const std::function<void()>& f, const std::string& part) {
    try {
      f();
      ADD_FAILURE() << "no error for " << part;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
    EXPECT_EQ(op.resolvent(0), before) << part;
    EXPECT_EQ(op.size(), 4u) << part;
  };
  EnteringPatch p;
  p.slot = 9;
  expectMessage([&] { op.add({p}); }, "slot 9 of 8");
  p.slot = 2;
  expectMessage([&] { op.add({p}); }, "slot 2 is taken");
  p.slot = 5;
  p.row = {{6, 0.1f}};
  expectMessage([&] { op.add({p}); }, "couples to slot 6, which is free");
  p.row.clear();
  p.column = {{1, -0.5f}};
  expectMessage([&] { op.add({p}); }, "invalid value");
  p.column.clear();
  p.albedo = glm::vec3(1.0f);
  expectMessage([&] { op.add({p}); }, "outside [0, 1)");
  expectMessage([&] { op.remove({6}); }, "slot 6 is not occupied");
  expectMessage([&] { op.remove({1, 1}); }, "given twice");
  expectMessage([&] { op.radiosity(std::vector<glm::dvec3>(3)); }, "a vector of 3 for 8 slots");
}

// Timings, not a test (run with --gtest_also_run_disabled_tests): adding and removing k
// patches against a fresh factorization of the same set, side by side, at BOUNCE_SLOTS slots
// (default 2048) with k = slots / 64 and 256 entries per row and column.
TEST(LocalOperator, DISABLED_UpdateAgainstRefreshTimings) {
  const char* env = std::getenv("BOUNCE_SLOTS");
  const uint32_t C = env ? uint32_t(std::atoi(env)) : 2048u, k = C / 64, perRow = 256;
  auto seconds = [](auto&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::mt19937 rng(1);
  auto couplings = [&](uint32_t lo, uint32_t hi, float value) {
    std::vector<Coupling> c;
    for (uint32_t e = 0; e < perRow; ++e) c.push_back({lo + uint32_t(rng() % (hi - lo)), value / perRow});
    return c;
  };
  LocalOperator op(C);
  for (uint32_t first = 0; first < C - k; first += 512) {  // fill C - k slots in batches
    std::vector<EnteringPatch> in;
    const uint32_t count = std::min(512u, C - k - first);
    for (uint32_t s = first; s < first + count; ++s)
      in.push_back({s, glm::vec3(0.7f), couplings(0, first + count, 0.9f), first ? couplings(0, first, 0.45f)
                                                                                 : std::vector<Coupling>{}});
    op.add(in);
  }
  std::vector<uint32_t> leaving(k);
  std::iota(leaving.begin(), leaving.end(), 0u);
  const double remove = seconds([&] { op.remove(leaving); });
  std::vector<EnteringPatch> in;
  for (uint32_t s = 0; s < k; ++s)
    in.push_back({s, glm::vec3(0.7f), couplings(k, C - k, 0.9f), couplings(k, C - k, 0.45f)});
  const double add = seconds([&] { op.add(in); });
  const double refresh = seconds([&] { op.refresh(); });
  std::printf("%u slots, k = %u: remove %.3f s, add %.3f s, refresh %.3f s: add + remove = refresh / %.1f\n", C, k,
              remove, add, refresh, refresh / (add + remove));
}
