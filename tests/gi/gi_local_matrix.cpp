// The local matrix (engine/local/local_matrix.h) on the Cornell Box's form factors: filled
// through a LocalSet it equals the global transport; the boundary term's light from outside
// the set, measured against the global solution (black outside, the outside's direct light,
// the outside's own radiosity); bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/bake/form_factors.h"
#include "engine/bake/patches.h"
#include "engine/bake/reference.h"
#include "engine/error.h"
#include "engine/local/far_field.h"
#include "engine/local/local_matrix.h"
#include "engine/scene/scene.h"

using namespace bounce;

namespace {

struct Scene {
  bake::PatchSet patches;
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
    r.patches = bake::buildPatches(render, size, bake::PatchOptions{});
    bake::FormFactorOptions fo;
    fo.raysPerPatch = 512;
    r.F = bake::computeFormFactors(render, r.patches, fo);
    for (const bake::Patch& p : r.patches.patches) {
      r.albedo.push_back(p.albedo);
      r.sites.push_back({p.centre, p.area});
    }
    return r;
  }();
  return s;
}

local::RowSource rowsOf(const bake::SparseMatrix& F) {
  return [&F](uint32_t p) {
    const size_t a = F.rowStart[p], b = F.rowStart[p + 1];
    return local::RowView{{F.column.data() + a, b - a}, {F.value.data() + a, b - a}};
  };
}

std::vector<glm::vec3> randomB0(uint32_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec3> b0(n);
  for (glm::vec3& v : b0) v = glm::vec3(u(rng), u(rng), u(rng));
  return b0;
}

double l1(glm::dvec3 v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); }

// Mean and largest relative L1 error of the members' H against the global solution.
std::pair<double, double> memberError(const local::LocalMatrix& m, const std::vector<glm::dvec3>& h,
                                      const std::vector<glm::dvec3>& exact) {
  double sum = 0, worst = 0;
  uint32_t count = 0;
  for (uint32_t p = 0; p < m.patchCount(); ++p) {
    if (m.slotOf(p) < 0) continue;
    const double e = l1(h[p] - exact[p]) / l1(exact[p]);
    sum += e, worst = std::max(worst, e), ++count;
  }
  return {sum / count, worst};
}

}  // namespace

TEST(LocalMatrix, FilledThroughALocalSetItEqualsTheGlobalTransport) {
  const Scene& s = cornell();
  const uint32_t n = s.F.rows;
  local::LocalSetOptions o;
  o.budget = n;
  o.maxSwaps = 40;
  local::LocalSet set(s.sites, o);
  local::LocalMatrix m(s.albedo, n, rowsOf(s.F));
  int updates = 0;
  for (local::SetChange c = set.update({glm::vec3(278, 273, -800), {0, 0, 1}}); !c.empty();
       c = set.update({glm::vec3(278, 273, -800), {0, 0, 1}})) {
    m.apply(c);
    ++updates;
  }
  EXPECT_EQ(m.size(), n);
  EXPECT_EQ(updates, int((n + 39) / 40));
  const std::vector<glm::vec3> b0 = randomB0(n, 1);
  const std::vector<glm::dvec3> h = m.irradiance(b0);
  const std::vector<glm::dvec3> exact = bake::referenceIndirect(s.F, s.albedo, b0, bake::kInfiniteBounces);
  const auto [mean, worst] = memberError(m, h, exact);
  EXPECT_LT(worst, 1e-4) << "mean " << mean;
}

// Half the box in the set: the light from the other half, measured. Black outside (the
// original's zeroing), the outside's direct light B0 (what the boundary term gives patches
// never in the set), and the outside's own radiosity (patches that were in the set and left:
// exact while the light does not change).
TEST(LocalMatrix, TheBoundaryTermBringsTheLightFromOutside) {
  const Scene& s = cornell();
  const uint32_t n = s.F.rows;
  const std::vector<glm::vec3> b0 = randomB0(n, 2);
  const std::vector<glm::dvec3> exact = bake::referenceIndirect(s.F, s.albedo, b0, bake::kInfiniteBounces);
  local::SetChange all, half;
  for (uint32_t p = 0; p < n; ++p) all.entering.push_back(p);
  for (uint32_t p = n / 2; p < n; ++p) half.leaving.push_back(p);
  // Patches never in the set: the boundary from their B0.
  local::LocalMatrix fresh(s.albedo, n, rowsOf(s.F));
  local::SetChange firstHalf;
  for (uint32_t p = 0; p < n / 2; ++p) firstHalf.entering.push_back(p);
  fresh.apply(firstHalf);
  const auto black = memberError(fresh, fresh.irradiance(b0, false), exact);
  const auto direct = memberError(fresh, fresh.irradiance(b0, true), exact);
  // Patches that left after a frame with everything in: the boundary from their radiosity.
  local::LocalMatrix left(s.albedo, n, rowsOf(s.F));
  left.apply(all);
  left.irradiance(b0);
  left.apply(half);
  const auto kept = memberError(left, left.irradiance(b0, true), exact);
  std::printf("half the Cornell Box in the set (%u of %u patches), error of its H against the global solution, "
              "mean / max: black outside %.3f / %.3f, outside B0 %.3f / %.3f, outside radiosity %.2e / %.2e\n",
              n / 2, n, black.first, black.second, direct.first, direct.second, kept.first, kept.second);
  EXPECT_LT(direct.first, 0.6 * black.first);  // measured: 0.37 against 0.65
  EXPECT_LT(kept.second, 1e-4);
}

TEST(LocalMatrix, BadInputIsNamedAndChangesNothing) {
  const Scene& s = cornell();
  const uint32_t n = s.F.rows;
  EXPECT_THROW(local::LocalMatrix(s.albedo, n + 1, rowsOf(s.F)), Error);
  local::LocalMatrix m(s.albedo, 8, rowsOf(s.F));
  m.apply({{}, {1, 2, 3}});
  auto message = [&](const local::SetChange& c) {
    try {
      m.apply(c);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({{}, {2}}).find("patch 2 cannot enter: it is in the set already"), std::string::npos);
  EXPECT_NE(message({{5}, {}}).find("patch 5 cannot leave: it is not in the set"), std::string::npos);
  EXPECT_NE(message({{}, {10, 11, 12, 13, 14, 15}}).find("9 patches would exceed the 8 slots"), std::string::npos);
  EXPECT_NE(message({{}, {n}}).find("beyond the scene's"), std::string::npos);
  EXPECT_EQ(m.size(), 3u);
  EXPECT_TRUE(m.slotOf(1) >= 0 && m.slotOf(2) >= 0 && m.slotOf(3) >= 0);
  EXPECT_THROW(m.irradiance(std::vector<glm::vec3>(3)), Error);
}

// The far rows sum each patch's row per cluster: under a uniform radiosity every patch's far
// irradiance is its row sum, and a cluster's light reaches exactly the patches whose rows
// name one of its patches.
TEST(LocalMatrix, FarRowsSumTheFormFactorsPerCluster) {
  const Scene& s = cornell();
  const uint32_t n = s.F.rows;
  const local::FarField far = local::buildFarField(n, rowsOf(s.F), 32);
  EXPECT_EQ(far.clusters, (n + 31) / 32);
  std::vector<float> area;
  for (const local::PatchSite& site : s.sites) area.push_back(site.area);
  const std::vector<glm::dvec3> h = local::farIrradiance(far, area, std::vector<glm::vec3>(n, glm::vec3(1)));
  for (uint32_t j = 0; j < n; ++j) ASSERT_NEAR(h[j].x, s.F.rowSum(j), 1e-5) << "patch " << j;
  // One lit cluster: only rows reaching it see light, as much as their entries into it.
  std::vector<glm::vec3> one(n, glm::vec3(0));
  for (uint32_t k = 64; k < 96 && k < n; ++k) one[k] = glm::vec3(2);
  const std::vector<glm::dvec3> lit = local::farIrradiance(far, area, one);
  for (uint32_t j = 0; j < n; ++j) {
    double into = 0;
    for (uint64_t e = s.F.rowStart[j]; e < s.F.rowStart[j + 1]; ++e)
      if (s.F.column[e] >= 64 && s.F.column[e] < 96) into += s.F.value[e];
    ASSERT_NEAR(lit[j].x, 2 * into, 1e-5) << "patch " << j;
  }
  EXPECT_THROW(local::buildFarField(n, rowsOf(s.F), 0), Error);
}
