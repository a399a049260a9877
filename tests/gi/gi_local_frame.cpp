// The local-matrix GI chain in the standard frame (passes/local_matrix/local_radiosity.h):
// on the Cornell Box with half its patches in the set, frames run the chain while the streamer
// fills the set and stop once it has settled (static camera and light); the members' H equals
// the CPU reference of the published operator; the image is lit indirectly; no validation
// message.
#include <gtest/gtest.h>

#include "engine/bake/bake_scene.h"
#include "engine/camera/scene_view.h"
#include "engine/error.h"
#include "engine/local/local_matrix.h"
#include "passes/local_matrix/local_radiosity.h"
#include "passes/renderer.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

bool hasPass(const fg::CompiledGraph& plan, const std::string& name) {
  for (const std::string& n : plan.passNames())
    if (n == name) return true;
  return false;
}

double l1(glm::dvec3 v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); }

class GiLocalFrame : public test::VulkanTest {};

}  // namespace

TEST_F(GiLocalFrame, TheChainStreamsSettlesAndEqualsItsCpuReference) {
  const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
  bake::BakeParams params;
  params.patches.targetCount = 300;
  params.formFactors.raysPerPatch = 256;
  params.compression = bake::Compression::None;
  scene::Scene render;
  const bake::Bake bake = bake::bakeScene(source, params, &render);
  const bake::SparseMatrix& F = bake.formFactors;
  auto rows = [&F](uint32_t p) {
    const size_t a = F.rowStart[p], b = F.rowStart[p + 1];
    return local::RowView{{F.column.data() + a, b - a}, {F.value.data() + a, b - a}};
  };
  passes::LocalGiOptions options;
  options.streamer.set.budget = uint32_t(bake.patches.size() / 2);
  options.streamer.set.maxSwaps = 32;
  // No far field: its bounced light of outside patches would feed the boundary term on later
  // GI frames (tests/gi/gi_local_gpu.cpp checks that part against its reference).
  options.farCluster = 0;
  auto chain = std::make_unique<passes::LocalRadiosity>(ctx(), bake.patches, uint32_t(render.vertices.size()), rows,
                                                        options);
  passes::LocalRadiosity& gi = *chain;
  passes::Renderer r(ctx(), render, {}, std::move(chain));
  passes::FrameParams frame;
  frame.camera = camera::initialCamera(render);
  frame.lights = camera::initialLights(render);
  // Frames until the streamer has settled and its last operator is in.
  int giFrames = 0;
  for (int f = 0; f < 200; ++f) {
    r.renderOffscreen(frame, {32, 32}, false);
    giFrames += hasPass(r.plan(), "gi local gather");
    if (f > 2 && !hasPass(r.plan(), "gi local stream")) {
      gi.streamer().waitUntilIdle();
      if (!gi.streamer().latest(gi.gather().version())) break;
    }
  }
  ASSERT_FALSE(gi.streamer().error()) << *gi.streamer().error();
  EXPECT_GE(giFrames, 1);
  r.renderOffscreen(frame, {32, 32}, false);
  EXPECT_FALSE(hasPass(r.plan(), "gi local gather")) << "nothing changed: the chain must not run";
  // The CPU reference of the operator in use: the same members in the same slots.
  const std::shared_ptr<const local::LocalSnapshot> snap = gi.inUse();
  ASSERT_NE(snap, nullptr);
  EXPECT_EQ(snap->updates, (options.streamer.set.budget + 31) / 32);  // filled 32 patches an update
  std::vector<glm::vec3> albedo;
  for (const bake::Patch& p : bake.patches.patches) albedo.push_back(p.albedo);
  local::LocalMatrix cpu(albedo, options.streamer.set.budget, rows);
  local::SetChange all;
  for (int p : snap->patchInSlot) all.entering.push_back(uint32_t(p));
  cpu.apply(all);
  const std::vector<glm::vec3> b0 = gi.readPrimary(), h = gi.readIrradiance();
  const std::vector<glm::dvec3> want = cpu.irradiance(b0);
  double worst = 0, energy = 0;
  for (uint32_t p = 0; p < cpu.patchCount(); ++p)
    if (cpu.slotOf(p) >= 0) {
      worst = std::max(worst, l1(glm::dvec3(h[p]) - want[p]) / std::max(l1(want[p]), 1e-6));
      energy += l1(glm::dvec3(h[p]));
    }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(energy, 0.0);
  EXPECT_EQ(ctx().validationMessageCount(), 0u);
}
