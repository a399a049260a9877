// Frame graph barrier phase without a GPU: each barrier's stages, accesses and layouts come
// from the access table; reads merge; aliasing and imports start and end where they should.
#include <gtest/gtest.h>

#include "framegraph/graph.h"

namespace fg = bounce::fg;
using fg::Access;

namespace {

const fg::BufferDesc kBuffer{4096};
const fg::ImageDesc kImage{VK_FORMAT_R16G16B16A16_SFLOAT, {64, 32}};

void noop(fg::PassContext&) {}

// Barriers recorded before `pass` on resource `resource`.
std::vector<fg::Barrier> barriersOn(const fg::CompiledGraph& plan, const char* pass,
                                    const char* resource) {
  const fg::CompiledPass* p = plan.findPass(pass);
  EXPECT_NE(p, nullptr) << pass;
  std::vector<fg::Barrier> out;
  if (!p) return out;
  for (const fg::Barrier& b : p->barriers)
    if (b.resource == plan.findResource(resource)) out.push_back(b);
  return out;
}

}  // namespace

TEST(FramegraphBarriers, ComputeWriteThenFragmentSample) {
  fg::Graph g;
  fg::ImageHandle img;
  g.addPass("compute", [&](fg::PassBuilder& b) { img = b.write(b.create("img", kImage), Access::StorageWriteCompute); },
            noop);
  g.addPass("shade",
            [&](fg::PassBuilder& b) {
              b.read(img, Access::SampledFragment);
              b.sideEffect();
            },
            noop);
  fg::CompiledGraph plan = g.compile();

  auto first = barriersOn(plan, "compute", "img");
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].oldLayout, VK_IMAGE_LAYOUT_UNDEFINED);
  EXPECT_EQ(first[0].newLayout, VK_IMAGE_LAYOUT_GENERAL) << "storage images use GENERAL";
  EXPECT_EQ(first[0].dstStage, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT);
  EXPECT_EQ(first[0].dstAccess, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);

  auto raw = barriersOn(plan, "shade", "img");
  ASSERT_EQ(raw.size(), 1u);
  EXPECT_EQ(raw[0].srcStage, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT);
  EXPECT_EQ(raw[0].srcAccess, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);
  EXPECT_EQ(raw[0].dstStage, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT);
  EXPECT_EQ(raw[0].dstAccess, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
  EXPECT_EQ(raw[0].oldLayout, VK_IMAGE_LAYOUT_GENERAL);
  EXPECT_EQ(raw[0].newLayout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
}

TEST(FramegraphBarriers, ConsecutiveReadsMergeAndTheNextWriteWaitsForAll) {
  fg::Graph g;
  fg::BufferHandle buf = g.importBuffer("data", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle v1;
  g.addPass("write", [&](fg::PassBuilder& b) { v1 = b.write(buf, Access::StorageWriteCompute); }, noop);
  g.addPass("readCompute", [&](fg::PassBuilder& b) { b.read(v1, Access::StorageReadCompute); b.sideEffect(); }, noop);
  g.addPass("readVertex", [&](fg::PassBuilder& b) { b.read(v1, Access::VertexBuffer); b.sideEffect(); }, noop);
  g.addPass("rewrite", [&](fg::PassBuilder& b) { b.write(v1, Access::TransferDst); }, noop);
  fg::CompiledGraph plan = g.compile();
  ASSERT_EQ(plan.passNames(), (std::vector<std::string>{"write", "readCompute", "readVertex", "rewrite"}));

  auto merged = barriersOn(plan, "readCompute", "data");
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_EQ(merged[0].srcStage, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT);
  EXPECT_EQ(merged[0].srcAccess, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);
  EXPECT_EQ(merged[0].dstStage, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT |
                                    VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT);
  EXPECT_EQ(merged[0].dstAccess, VK_ACCESS_2_SHADER_STORAGE_READ_BIT |
                                     VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT);
  EXPECT_TRUE(barriersOn(plan, "readVertex", "data").empty()) << "reads merge";

  auto war = barriersOn(plan, "rewrite", "data");
  ASSERT_EQ(war.size(), 1u);
  EXPECT_EQ(war[0].srcStage, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT |
                                 VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT);
  EXPECT_EQ(war[0].srcAccess, 0u) << "write-after-read needs only an execution dependency";
  EXPECT_EQ(war[0].dstStage, VK_PIPELINE_STAGE_2_TRANSFER_BIT);
  EXPECT_EQ(war[0].dstAccess, VK_ACCESS_2_TRANSFER_WRITE_BIT);
}

// A storage write read back as a uniform texel buffer (the vertex gather's B): the reader
// waits with the sampled-read access synchronization validation asks for.
TEST(FramegraphBarriers, TexelBufferReadWaitsAsASampledRead) {
  fg::Graph g;
  fg::BufferHandle buf = g.importBuffer("data", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle v1;
  g.addPass("write", [&](fg::PassBuilder& b) { v1 = b.write(buf, Access::StorageWriteCompute); }, noop);
  g.addPass("texel", [&](fg::PassBuilder& b) { b.read(v1, Access::TexelReadCompute); b.sideEffect(); }, noop);
  fg::CompiledGraph plan = g.compile();
  auto raw = barriersOn(plan, "texel", "data");
  ASSERT_EQ(raw.size(), 1u);
  EXPECT_EQ(raw[0].srcAccess, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);
  EXPECT_EQ(raw[0].dstStage, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT);
  EXPECT_EQ(raw[0].dstAccess, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
}

TEST(FramegraphBarriers, WriteAfterWrite) {
  fg::Graph g;
  fg::BufferHandle buf = g.importBuffer("data", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle v1;
  g.addPass("copy", [&](fg::PassBuilder& b) { v1 = b.write(buf, Access::TransferDst); }, noop);
  g.addPass("update", [&](fg::PassBuilder& b) { b.write(v1, Access::StorageReadWriteCompute); }, noop);
  fg::CompiledGraph plan = g.compile();
  auto waw = barriersOn(plan, "update", "data");
  ASSERT_EQ(waw.size(), 1u);
  EXPECT_EQ(waw[0].srcStage, VK_PIPELINE_STAGE_2_TRANSFER_BIT);
  EXPECT_EQ(waw[0].srcAccess, VK_ACCESS_2_TRANSFER_WRITE_BIT);
  EXPECT_EQ(waw[0].dstStage, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT);
  EXPECT_EQ(waw[0].dstAccess,
            VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);
}

TEST(FramegraphBarriers, ReadsInDifferentLayoutsDoNotMerge) {
  fg::Graph g;
  fg::ImageHandle img;
  g.addPass("draw", [&](fg::PassBuilder& b) { img = b.write(b.create("img", kImage), Access::ColorAttachment); }, noop);
  g.addPass("sample", [&](fg::PassBuilder& b) { b.read(img, Access::SampledCompute); b.sideEffect(); }, noop);
  g.addPass("storage", [&](fg::PassBuilder& b) { b.read(img, Access::StorageReadCompute); b.sideEffect(); }, noop);
  fg::CompiledGraph plan = g.compile();
  auto a = barriersOn(plan, "sample", "img");
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].oldLayout, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
  EXPECT_EQ(a[0].newLayout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
  auto b = barriersOn(plan, "storage", "img");
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].oldLayout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
  EXPECT_EQ(b[0].newLayout, VK_IMAGE_LAYOUT_GENERAL);
  EXPECT_EQ(b[0].srcStage, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT);
  EXPECT_EQ(b[0].srcAccess, 0u);
}

TEST(FramegraphBarriers, AliasedPhysicalStartsFromUndefinedAfterPreviousUser) {
  fg::Graph g;
  fg::ImageHandle out = g.importImage("out", VK_NULL_HANDLE, VK_NULL_HANDLE, kImage);
  fg::ImageHandle a, b;
  g.addPass("makeA", [&](fg::PassBuilder& pb) { a = pb.write(pb.create("a", kImage), Access::StorageWriteCompute); }, noop);
  g.addPass("useA",
            [&](fg::PassBuilder& pb) {
              pb.read(a, Access::SampledFragment);
              b = pb.write(pb.create("b", kImage), Access::ColorAttachment);
            },
            noop);
  fg::ImageHandle c;
  g.addPass("makeC",
            [&](fg::PassBuilder& pb) {
              pb.read(b, Access::SampledCompute);
              c = pb.write(pb.create("c", kImage), Access::StorageWriteCompute);
            },
            noop);
  g.addPass("final",
            [&](fg::PassBuilder& pb) {
              pb.read(c, Access::TransferSrc);
              pb.write(out, Access::TransferDst);
            },
            noop);
  fg::CompiledGraph plan = g.compile();
  ASSERT_EQ(plan.resources[plan.findResource("a")].physical,
            plan.resources[plan.findResource("c")].physical);
  auto first = barriersOn(plan, "makeC", "c");
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].oldLayout, VK_IMAGE_LAYOUT_UNDEFINED) << "new contents on an aliased image";
  EXPECT_EQ(first[0].newLayout, VK_IMAGE_LAYOUT_GENERAL);
  EXPECT_EQ(first[0].srcStage, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT)
      << "waits for the previous user of the memory (a, sampled in useA)";
  EXPECT_EQ(first[0].srcAccess, 0u);
}

TEST(FramegraphBarriers, ImportedImageEndsInRequestedFinalLayout) {
  fg::Graph g;
  fg::ImageHandle swap = g.importImage("swapchain", VK_NULL_HANDLE, VK_NULL_HANDLE, kImage,
                                       Access::None, Access::Present);
  g.addPass("display", [&](fg::PassBuilder& b) { b.write(swap, Access::ColorAttachment); }, noop);
  fg::CompiledGraph plan = g.compile();
  auto first = barriersOn(plan, "display", "swapchain");
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].oldLayout, VK_IMAGE_LAYOUT_UNDEFINED);
  EXPECT_EQ(first[0].newLayout, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
  EXPECT_EQ(first[0].srcStage, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT);
  ASSERT_EQ(plan.finalBarriers.size(), 1u);
  const fg::Barrier& last = plan.finalBarriers[0];
  EXPECT_EQ(last.oldLayout, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
  EXPECT_EQ(last.newLayout, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
  EXPECT_EQ(last.srcStage, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT);
  EXPECT_EQ(last.srcAccess,
            VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
}

TEST(FramegraphBarriers, ImportReadInItsInitialStateNeedsNoBarrier) {
  for (bool alsoCompute : {false, true}) {
    fg::Graph g;
    fg::ImageHandle tex = g.importImage("texture", VK_NULL_HANDLE, VK_NULL_HANDLE, kImage,
                                        Access::SampledFragment, Access::SampledFragment);
    g.addPass("shade", [&](fg::PassBuilder& b) { b.read(tex, Access::SampledFragment); b.sideEffect(); }, noop);
    if (alsoCompute)
      g.addPass("shade2", [&](fg::PassBuilder& b) { b.read(tex, Access::SampledCompute); b.sideEffect(); }, noop);
    fg::CompiledGraph plan = g.compile();
    auto first = barriersOn(plan, "shade", "texture");
    if (!alsoCompute) {
      EXPECT_TRUE(first.empty()) << "covered by the initial fragment read";
      EXPECT_TRUE(plan.finalBarriers.empty()) << "already in the final state";
      continue;
    }
    // The compute read is not covered by the initial fragment read; both reads form one
    // group with one barrier before the first of them.
    ASSERT_EQ(first.size(), 1u);
    EXPECT_EQ(first[0].dstStage,
              VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT | VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT);
    EXPECT_EQ(first[0].oldLayout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    EXPECT_EQ(first[0].newLayout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    EXPECT_TRUE(barriersOn(plan, "shade2", "texture").empty());
  }
}

TEST(FramegraphBarriers, HistoryPreviousKeepsLastFramesLayout) {
  fg::HistoryStore store;
  for (int frame = 0; frame < 2; ++frame) {
    fg::Graph g;
    fg::HistoryImage h = g.useHistory(store, "taa", kImage);
    g.addPass("resolve",
              [&](fg::PassBuilder& b) {
                b.read(h.previous, Access::SampledCompute);
                b.write(h.current, Access::StorageWriteCompute);
              },
              noop);
    fg::CompiledGraph plan = g.compile();
    auto prev = barriersOn(plan, "resolve", "taa.previous");
    ASSERT_EQ(prev.size(), 1u);
    EXPECT_EQ(prev[0].oldLayout,
              frame == 0 ? VK_IMAGE_LAYOUT_UNDEFINED : VK_IMAGE_LAYOUT_GENERAL)
        << "frame " << frame << ": last frame's current was written as a storage image";
    EXPECT_EQ(prev[0].newLayout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    auto cur = barriersOn(plan, "resolve", "taa.current");
    ASSERT_EQ(cur.size(), 1u);
    EXPECT_EQ(cur[0].oldLayout, VK_IMAGE_LAYOUT_UNDEFINED) << "current is overwritten";
    const fg::Physical& ph = plan.physicals[plan.resources[plan.findResource("taa.current")].physical];
    EXPECT_EQ(ph.usage, uint32_t(VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_STORAGE_BIT))
        << "both copies carry the usage of both roles";
    store.endFrame(plan);
  }
}

TEST(FramegraphBarriers, DepthWriteThenSampledShadowMap) {
  const fg::ImageDesc depth{VK_FORMAT_D32_SFLOAT, {256, 256}, 6, 1, true};
  fg::Graph g;
  fg::ImageHandle map;
  g.addPass("shadow", [&](fg::PassBuilder& b) { map = b.write(b.create("shadow map", depth), Access::DepthAttachment); }, noop);
  g.addPass("depthTest", [&](fg::PassBuilder& b) { b.read(map, Access::DepthRead); b.sideEffect(); }, noop);
  g.addPass("shade", [&](fg::PassBuilder& b) { b.read(map, Access::SampledFragment); b.sideEffect(); }, noop);
  fg::CompiledGraph plan = g.compile();
  const VkPipelineStageFlags2 tests =
      VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
  auto ro = barriersOn(plan, "depthTest", "shadow map");
  ASSERT_EQ(ro.size(), 1u);
  EXPECT_EQ(ro[0].srcStage, tests);
  EXPECT_EQ(ro[0].srcAccess, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                                 VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
  EXPECT_EQ(ro[0].oldLayout, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
  EXPECT_EQ(ro[0].newLayout, VK_IMAGE_LAYOUT_DEPTH_STENCIL_READ_ONLY_OPTIMAL);
  auto sampled = barriersOn(plan, "shade", "shadow map");
  ASSERT_EQ(sampled.size(), 1u) << "a read in another layout is a new group";
  EXPECT_EQ(sampled[0].srcStage, tests);
  EXPECT_EQ(sampled[0].dstStage, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT);
  EXPECT_EQ(sampled[0].newLayout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
  EXPECT_EQ(plan.resources[plan.findResource("shadow map")].usage,
            uint32_t(VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT));
}
