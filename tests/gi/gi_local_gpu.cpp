// The local matrix's GPU nodes (passes/local_matrix/local_gather.h) against their CPU
// reference (local::LocalMatrix::irradiance) on the Cornell Box's form factors: a first set,
// then a change of members (the stream node runs again, departed patches keep their H and
// send their bounced light back through the boundary term), bit-for-bit independence from
// the binding size, and bad snapshots.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "engine/bake/form_factors.h"
#include "engine/bake/patches.h"
#include "engine/error.h"
#include "engine/local/local_streamer.h"
#include "engine/scene/scene.h"
#include "engine/vk/context.h"
#include "framegraph/pool.h"
#include "engine/bake/reference.h"
#include "engine/local/far_field.h"
#include "passes/local_matrix/far_field.h"
#include "passes/local_matrix/local_gather.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

struct Scene {
  bake::SparseMatrix F;
  std::vector<glm::vec3> albedo;
  std::vector<float> area;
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
      r.area.push_back(p.area);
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

double l1(glm::dvec3 v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); }

class GiLocalGpu : public test::VulkanTest {
 protected:
  // One GI frame of the nodes: B0 uploaded, H read back.
  std::vector<glm::vec3> frame(passes::LocalGather& gather, vk::Buffer& b0, vk::Buffer& h,
                               const std::vector<glm::vec3>& primary, fg::ResourcePool& pool,
                               passes::FarFieldPass* far = nullptr, const vk::Buffer* patches = nullptr) {
    std::vector<glm::vec4> padded(primary.size());
    for (size_t i = 0; i < primary.size(); ++i) padded[i] = glm::vec4(primary[i], 0);
    b0.upload(padded.data(), padded.size() * 16);
    fg::Graph g;
    const fg::BufferHandle in = g.importBuffer("b0", b0.buffer, {b0.size});
    const fg::BufferHandle out = g.importBuffer("h", h.buffer, {h.size}, fg::Access::None, fg::Access::HostRead);
    const passes::LocalGather::Outputs o = gather.addToGraph(g, in, out);  // h: read back through its import
    if (far) {
      const fg::BufferHandle p = g.importBuffer("patches", patches->buffer, {patches->size});
      far->addToGraph(g, in, o.bounced, o.members, p, o.h);
    }
    const fg::CompiledGraph plan = g.compile();
    ctx().submitAndWait([&](VkCommandBuffer cmd) { g.execute(plan, cmd, pool); });
    std::vector<glm::vec4> got(primary.size());
    h.download(got.data(), got.size() * 16);
    return std::vector<glm::vec3>(got.begin(), got.end());
  }
};

}  // namespace

TEST_F(GiLocalGpu, StreamAndGatherEqualTheCpuReference) {
  const Scene& s = cornell();
  const uint32_t n = s.F.rows, capacity = 100;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec3> b0(n);
  for (glm::vec3& v : b0) v = glm::vec3(u(rng), u(rng), u(rng));
  // fp32 R in one binding, then in 2 chunks; R - I in halves (its error: below 1e-3 of H).
  struct Case {
    VkDeviceSize cap;
    bool half;
    double tolerance;
  };
  VkDeviceSize fp32Bytes = 0;
  for (const Case& k : {Case{0, false, 1e-5}, Case{32 * 1024, false, 1e-5}, Case{0, true, 1e-3}}) {
    const VkDeviceSize cap = k.cap;
    local::LocalMatrix m(s.albedo, capacity, rowsOf(s.F));
    passes::LocalGather gather(ctx(), n, capacity, vk::bindingLimits(ctx(), cap), k.half);
    if (!k.half) fp32Bytes = gather.bytes();
    else EXPECT_LT(gather.bytes(), fp32Bytes);
    vk::Buffer b0Buffer(ctx(), VkDeviceSize(n) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible,
                        "b0");
    vk::Buffer hBuffer(ctx(), VkDeviceSize(n) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible,
                       "h");
    std::vector<glm::vec4> zeros(n, glm::vec4(0));
    hBuffer.upload(zeros.data(), zeros.size() * 16);
    fg::ResourcePool pool(ctx().device(), ctx().physicalDevice());
    // Frame 1: patches 0..99. Frame 2: 20 leave, 20 others enter.
    local::SetChange first, second;
    for (uint32_t p = 0; p < capacity; ++p) first.entering.push_back(p);
    for (uint32_t p = 0; p < 20; ++p) second.leaving.push_back(p * 5);
    for (uint32_t p = 0; p < 20; ++p) second.entering.push_back(capacity + p * 3);
    std::vector<glm::vec3> previous;
    for (const local::SetChange* change : {&first, &second}) {
      m.apply(*change);
      gather.stage(local::snapshotOf(m));
      const std::vector<glm::vec3> h = frame(gather, b0Buffer, hBuffer, b0, pool);
      const std::vector<glm::dvec3> want = m.irradiance(b0);
      double worst = 0;
      for (uint32_t p = 0; p < n; ++p)
        if (m.slotOf(p) >= 0) worst = std::max(worst, l1(glm::dvec3(h[p]) - want[p]) / l1(want[p]));
      EXPECT_LT(worst, k.tolerance) << (change == &first ? "first set" : "changed set") << ", cap " << cap
                                    << (k.half ? ", half" : "");
      if (k.half) std::printf("half-precision R - I: worst relative error of H %.2e\n", worst);
      if (change == &second)
        for (uint32_t p : second.leaving) EXPECT_EQ(h[p], previous[p]) << "patch " << p << " keeps its H";
      previous = h;
      // Without a new snapshot the nodes run again on the same operator: the same H.
      EXPECT_EQ(frame(gather, b0Buffer, hBuffer, b0, pool), h);
    }
    ASSERT_EQ(ctx().validationMessageCount(), 0u);
  }
}

TEST_F(GiLocalGpu, BadSnapshotsAreNamed) {
  const Scene& s = cornell();
  const uint32_t n = s.F.rows;
  passes::LocalGather gather(ctx(), n, 50, vk::bindingLimits(ctx()));
  EXPECT_FALSE(gather.hasOperator());
  local::LocalMatrix other(s.albedo, 60, rowsOf(s.F));
  EXPECT_THROW(gather.stage(local::snapshotOf(other)), Error);  // another capacity
  local::LocalMatrix m(s.albedo, 50, rowsOf(s.F));
  m.apply({{}, {1, 2, 3}});
  local::LocalSnapshot bad = local::snapshotOf(m);
  bad.patchInSlot[0] = int(n) + 7;
  EXPECT_THROW(gather.stage(bad), Error);
  bad = local::snapshotOf(m);
  bad.resolvent[1].pop_back();
  EXPECT_THROW(gather.stage(bad), Error);
  EXPECT_THROW(passes::LocalGather(ctx(), n, n + 1, vk::bindingLimits(ctx())), Error);
}

// The far field after the local set's nodes, 3 bounces: every patch outside the set gets H
// from its far row and the clusters' radiosity, and its bounced light for the next bounce (the
// CPU reference from the members' bounced light of the same frame); members keep their exact
// H; against the global solution the outside patches' light, measured for 1 and 3 bounces.
TEST_F(GiLocalGpu, TheFarFieldLightsThePatchesOutsideTheSet) {
  const Scene& s = cornell();
  const uint32_t n = s.F.rows, capacity = n / 2;
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec3> b0(n);
  for (glm::vec3& v : b0) v = glm::vec3(u(rng), u(rng), u(rng));
  local::LocalMatrix m(s.albedo, capacity, rowsOf(s.F));
  local::SetChange half;
  for (uint32_t p = 0; p < capacity; ++p) half.entering.push_back(p);
  m.apply(half);
  const std::vector<glm::dvec3> members = m.irradiance(b0);
  const std::vector<glm::dvec3> exact = bake::referenceIndirect(s.F, s.albedo, b0, bake::kInfiniteBounces);
  const local::FarField far = local::buildFarField(n, rowsOf(s.F), 16);
  std::vector<glm::vec4> patchData;  // GiPatch: albedo, emission
  for (const glm::vec3& a : s.albedo) patchData.insert(patchData.end(), {glm::vec4(a, 0), glm::vec4(0)});
  vk::Buffer patches(ctx(), patchData.size() * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible,
                     "patches");
  patches.upload(patchData.data(), patchData.size() * 16);
  auto measure = [&](uint32_t bounces) {
    passes::FarFieldPass farPass(ctx(), far, s.area, bounces);
    passes::LocalGather gather(ctx(), n, capacity, vk::bindingLimits(ctx()));
    gather.stage(local::snapshotOf(m));
    vk::Buffer b0Buffer(ctx(), VkDeviceSize(n) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible,
                        "b0");
    vk::Buffer hBuffer(ctx(), VkDeviceSize(n) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible,
                       "h");
    const std::vector<glm::vec4> zeros(n, glm::vec4(0));
    hBuffer.upload(zeros.data(), zeros.size() * 16);
    fg::ResourcePool pool(ctx().device(), ctx().physicalDevice());
    const std::vector<glm::vec3> h = frame(gather, b0Buffer, hBuffer, b0, pool, &farPass, &patches);
    const std::vector<glm::vec3> gpuBounced = gather.readBounced();
    // The CPU reference from the members' bounced light as the frame made it.
    std::vector<glm::vec3> bounced(n, glm::vec3(0));
    std::vector<uint8_t> member(n, 0);
    for (uint32_t p = 0; p < n; ++p)
      if (m.slotOf(p) >= 0) member[p] = 1, bounced[p] = gpuBounced[p];
    const std::vector<glm::dvec3> want = local::farBounces(far, s.area, s.albedo, b0, member, bounced, bounces);
    double worst = 0, farError = 0;
    uint32_t outside = 0;
    for (uint32_t p = 0; p < n; ++p) {
      const glm::dvec3& w = member[p] ? members[p] : want[p];
      worst = std::max(worst, l1(glm::dvec3(h[p]) - w) / std::max(l1(w), 1e-12));
      if (member[p]) continue;
      worst = std::max(worst, l1(glm::dvec3(gpuBounced[p] - bounced[p])) / std::max(l1(glm::dvec3(bounced[p])), 1e-12));
      if (l1(exact[p]) > 0) farError += l1(glm::dvec3(h[p]) - exact[p]) / l1(exact[p]), ++outside;
    }
    EXPECT_LT(worst, 1e-5) << bounces << " bounces";
    std::printf("far field, clusters of 16, %u bounces, %u patches outside the set: mean error of their H against "
                "the global solution %.3f (black: 1)\n",
                bounces, outside, farError / outside);
    return farError / outside;
  };
  const double one = measure(1), three = measure(3);
  EXPECT_LT(one, 0.5);
  EXPECT_LT(three, one);  // more bounces carry more of the outside's light
  EXPECT_EQ(ctx().validationMessageCount(), 0u);
}
