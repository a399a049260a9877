// Frame graphs executed on a real device (lavapipe) with validation and synchronization
// validation: results are checked against CPU values, so wrong barriers, wrong aliasing or
// wrong history swaps show up as wrong numbers or validation messages.
#include <gtest/gtest.h>

#include <cstring>
#include <map>

#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "framegraph/pool.h"
#include "framegraph/timer.h"
#include "test_fg_accumulate_comp.spv.h"
#include "test_fg_fill_comp.spv.h"
#include "test_fg_image_add_comp.spv.h"
#include "test_fg_to_image_comp.spv.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;
using fg::Access;

namespace {

constexpr uint32_t kWidth = 16, kHeight = 8, kCount = kWidth * kHeight;
constexpr float kScale = 0.25f, kOffset = 3.0f;
const fg::ImageDesc kImage{VK_FORMAT_R32_SFLOAT, {kWidth, kHeight}};
const fg::BufferDesc kValues{kCount * sizeof(float)};

class FramegraphRun : public test::VulkanTest {
 protected:
  void SetUp() override {
    VulkanTest::SetUp();
    const VkDescriptorType storage = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    const VkDescriptorType image = VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;
    const VkShaderStageFlags cs = VK_SHADER_STAGE_COMPUTE_BIT;
    fill_ = vk::createComputePipeline(ctx(), spv_test_fg_fill_comp, {{0, storage, cs}}, 12, "fill");
    toImage_ = vk::createComputePipeline(ctx(), spv_test_fg_to_image_comp,
                                         {{0, storage, cs}, {1, image, cs}}, 8, "toImage");
    add_ = vk::createComputePipeline(ctx(), spv_test_fg_image_add_comp,
                                     {{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, cs}, {1, image, cs}},
                                     4, "add");
    accumulate_ = vk::createComputePipeline(ctx(), spv_test_fg_accumulate_comp,
                                            {{0, storage, cs}, {1, storage, cs}}, 8, "accumulate");
    sampler_ = vk::createSampler(ctx(), VK_FILTER_NEAREST, VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE);
    pool_ = std::make_unique<fg::ResourcePool>(ctx().device(), ctx().physicalDevice());
    host_ = vk::Buffer(ctx(), kValues.size, VK_BUFFER_USAGE_TRANSFER_DST_BIT, vk::MemoryUse::HostVisible,
                       "host");
    labels_ = {ctx().fn().cmdBeginDebugUtilsLabel, ctx().fn().cmdEndDebugUtilsLabel};
  }
  void TearDown() override {
    fill_ = {};
    toImage_ = {};
    add_ = {};
    accumulate_ = {};
    host_ = {};
    pool_.reset();
    vkDestroySampler(ctx().device(), sampler_, nullptr);
    VulkanTest::TearDown();
  }

  // fill: values[i] = i * kScale + kOffset
  fg::BufferHandle addFill(fg::Graph& g) {
    struct Data { fg::BufferHandle out; };
    return g.addPass<Data>("fill",
        [&](fg::PassBuilder& b, Data& d) { d.out = b.write(b.create("values", kValues), Access::StorageWriteCompute); },
        [this](const Data& d, fg::PassContext& pc) {
          vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, fill_.pipeline);
          vk::DescriptorWrites().buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.out)).push(ctx(), pc.cmd, fill_);
          struct { float scale, offset; uint32_t count; } push{kScale, kOffset, kCount};
          vkCmdPushConstants(pc.cmd, fill_.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
          vkCmdDispatch(pc.cmd, (kCount + 63) / 64, 1, 1);
        }).out;
  }

  fg::ImageHandle addToImage(fg::Graph& g, fg::BufferHandle values, const char* name) {
    struct Data { fg::BufferHandle in; fg::ImageHandle out; };
    return g.addPass<Data>(name,
        [&](fg::PassBuilder& b, Data& d) {
          d.in = b.read(values, Access::StorageReadCompute);
          d.out = b.write(b.create(std::string(name) + ".out", kImage), Access::StorageWriteCompute);
        },
        [this](const Data& d, fg::PassContext& pc) {
          vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, toImage_.pipeline);
          vk::DescriptorWrites()
              .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.in))
              .image(1, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, pc.view(d.out), VK_IMAGE_LAYOUT_GENERAL)
              .push(ctx(), pc.cmd, toImage_);
          uint32_t push[2] = {kWidth, kHeight};
          vkCmdPushConstants(pc.cmd, toImage_.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), push);
          vkCmdDispatch(pc.cmd, kWidth / 8, kHeight / 8, 1);
          images_[d.out.id] = pc.image(d.out);
        }).out;
  }

  // dst = src + add; src is sampled.
  fg::ImageHandle addAdd(fg::Graph& g, fg::ImageHandle src, const char* name, float add) {
    struct Data { fg::ImageHandle in, out; };
    return g.addPass<Data>(name,
        [&](fg::PassBuilder& b, Data& d) {
          d.in = b.read(src, Access::SampledCompute);
          d.out = b.write(b.create(std::string(name) + ".out", kImage), Access::StorageWriteCompute);
        },
        [this, add](const Data& d, fg::PassContext& pc) {
          vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, add_.pipeline);
          vk::DescriptorWrites()
              .image(0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pc.view(d.in),
                     fg::layoutOf(Access::SampledCompute), sampler_)
              .image(1, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, pc.view(d.out), VK_IMAGE_LAYOUT_GENERAL)
              .push(ctx(), pc.cmd, add_);
          vkCmdPushConstants(pc.cmd, add_.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(float), &add);
          vkCmdDispatch(pc.cmd, kWidth / 8, kHeight / 8, 1);
          images_[d.out.id] = pc.image(d.out);
        }).out;
  }

  // Copies an image into the host buffer, which ends in HostRead.
  void addImageReadback(fg::Graph& g, fg::ImageHandle image) {
    fg::BufferHandle host = g.importBuffer("host", host_.buffer, kValues, Access::None, Access::HostRead);
    struct Data { fg::ImageHandle in; fg::BufferHandle out; };
    g.addPass<Data>("readback",
        [&](fg::PassBuilder& b, Data& d) {
          d.in = b.read(image, Access::TransferSrc);
          d.out = b.write(host, Access::TransferDst);
        },
        [](const Data& d, fg::PassContext& pc) {
          VkBufferImageCopy region{};
          region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
          region.imageExtent = {kWidth, kHeight, 1};
          vkCmdCopyImageToBuffer(pc.cmd, pc.image(d.in), fg::layoutOf(Access::TransferSrc),
                                 pc.buffer(d.out), 1, &region);
        });
  }

  void run(fg::Graph& g, const fg::CompiledGraph& plan, fg::GpuTimer* timer = nullptr) {
    ctx().submitAndWait([&](VkCommandBuffer cmd) { g.execute(plan, cmd, *pool_, timer, &labels_, ctx().fn().cmdPipelineBarrier2); });
  }

  std::vector<float> hostValues() const {
    std::vector<float> v(kCount);
    std::memcpy(v.data(), host_.mapped, kValues.size);
    return v;
  }

  vk::Pipeline fill_, toImage_, add_, accumulate_;
  VkSampler sampler_ = VK_NULL_HANDLE;
  std::unique_ptr<fg::ResourcePool> pool_;
  vk::Buffer host_;
  fg::DebugLabels labels_;
  std::map<uint32_t, VkImage> images_;  // resource id -> image its pass wrote
};

TEST_F(FramegraphRun, ComputeChainToHostWithTimestamps) {
  ASSERT_NE(host_.mapped, nullptr);
  fg::Graph g;
  fg::BufferHandle values = addFill(g);
  fg::ImageHandle image = addToImage(g, values, "toImage");
  bool culledRan = false;
  g.addPass("unused",
            [&](fg::PassBuilder& b) { b.read(values, Access::StorageReadCompute); },
            [&](fg::PassContext&) { culledRan = true; });
  fg::ImageHandle plusHalf = addAdd(g, image, "add", 0.5f);
  addImageReadback(g, plusHalf);
  fg::CompiledGraph plan = g.compile();
  ASSERT_EQ(plan.passNames(), (std::vector<std::string>{"fill", "toImage", "add", "readback"}));

  fg::GpuTimer timer(ctx().device(), ctx().physicalDevice(), ctx().queueFamily());
  run(g, plan, timer.supported() ? &timer : nullptr);
  EXPECT_FALSE(culledRan);
  std::vector<float> got = hostValues();
  for (uint32_t i = 0; i < kCount; ++i) ASSERT_FLOAT_EQ(got[i], i * kScale + kOffset + 0.5f) << i;

  if (!timer.supported()) GTEST_SKIP() << "no timestamps on this queue";
  std::vector<fg::PassTiming> t = timer.results();
  ASSERT_EQ(t.size(), plan.passes.size());
  double total = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(t[i].name, plan.passes[i].name);
    EXPECT_GE(t[i].durationMs, 0.0);
    if (i > 0) {
      EXPECT_GE(t[i].startMs, t[i - 1].startMs) << "passes run in plan order";
    }
    total += t[i].durationMs;
  }
  EXPECT_EQ(t[0].startMs, 0.0);
  EXPECT_GT(total, 0.0);
}

TEST_F(FramegraphRun, AliasedImagesShareOneVkImageAndStayCorrect) {
  uint64_t createdAfterFirstFrame = 0;
  for (int frame = 0; frame < 2; ++frame) {
    images_.clear();
    fg::Graph g;
    fg::ImageHandle x = addToImage(g, addFill(g), "x");  // x lives toImage..y
    fg::ImageHandle y = addAdd(g, x, "y", 1.0f);
    fg::ImageHandle z = addAdd(g, y, "z", 1.0f);          // z starts after x's last use
    addImageReadback(g, z);
    fg::CompiledGraph plan = g.compile();
    ASSERT_EQ(plan.resources[x.id].physical, plan.resources[z.id].physical);
    ASSERT_NE(plan.resources[x.id].physical, plan.resources[y.id].physical);
    run(g, plan);
    EXPECT_EQ(images_.at(x.id), images_.at(z.id)) << "aliasing reuses the VkImage";
    EXPECT_NE(images_.at(x.id), images_.at(y.id));
    std::vector<float> got = hostValues();
    for (uint32_t i = 0; i < kCount; ++i) ASSERT_FLOAT_EQ(got[i], i * kScale + kOffset + 2.0f) << i;
    if (frame == 0) createdAfterFirstFrame = pool_->created();
  }
  EXPECT_EQ(pool_->created(), createdAfterFirstFrame) << "a rebuilt graph reuses pooled objects";
  EXPECT_EQ(pool_->imageCount(), 2u);
  EXPECT_EQ(pool_->bufferCount(), 1u);
}

TEST_F(FramegraphRun, HistoryBufferAccumulatesAcrossFrames) {
  fg::HistoryStore store;
  VkBuffer lastCurrent = VK_NULL_HANDLE;
  for (int frame = 1; frame <= 3; ++frame) {
    fg::Graph g;
    fg::HistoryBuffer h = g.useHistory(store, "count", kValues);
    EXPECT_EQ(h.valid, frame > 1);
    struct Data { fg::BufferHandle prev, cur; bool valid; };
    VkBuffer prevBuffer = VK_NULL_HANDLE, curBuffer = VK_NULL_HANDLE;
    const Data& acc = g.addPass<Data>("accumulate",
        [&](fg::PassBuilder& b, Data& d) {
          d.prev = b.read(h.previous, Access::StorageReadCompute);
          d.cur = b.write(h.current, Access::StorageWriteCompute);
          d.valid = h.valid;
        },
        [&](const Data& d, fg::PassContext& pc) {
          prevBuffer = pc.buffer(d.prev);
          curBuffer = pc.buffer(d.cur);
          vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, accumulate_.pipeline);
          vk::DescriptorWrites()
              .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, prevBuffer)
              .buffer(1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, curBuffer)
              .push(ctx(), pc.cmd, accumulate_);
          uint32_t push[2] = {d.valid ? 1u : 0u, kCount};
          vkCmdPushConstants(pc.cmd, accumulate_.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), push);
          vkCmdDispatch(pc.cmd, (kCount + 63) / 64, 1, 1);
        });
    fg::BufferHandle host = g.importBuffer("host", host_.buffer, kValues, Access::None, Access::HostRead);
    struct Copy { fg::BufferHandle in, out; };
    g.addPass<Copy>("readback",
        [&](fg::PassBuilder& b, Copy& d) {
          d.in = b.read(acc.cur, Access::TransferSrc);
          d.out = b.write(host, Access::TransferDst);
        },
        [](const Copy& d, fg::PassContext& pc) {
          VkBufferCopy region{0, 0, kValues.size};
          vkCmdCopyBuffer(pc.cmd, pc.buffer(d.in), pc.buffer(d.out), 1, &region);
        });
    run(g, g.compile());
    std::vector<float> got = hostValues();
    for (uint32_t i = 0; i < kCount; ++i) ASSERT_EQ(got[i], float(frame)) << "frame " << frame;
    EXPECT_NE(prevBuffer, curBuffer);
    if (frame > 1) {
      EXPECT_EQ(prevBuffer, lastCurrent) << "last frame's current is read as previous";
    }
    lastCurrent = curBuffer;
  }
  EXPECT_EQ(store.framesWritten("count"), 3u);
}

TEST_F(FramegraphRun, PoolFreesObjectsUnusedForKeepFrames) {
  pool_ = std::make_unique<fg::ResourcePool>(ctx().device(), ctx().physicalDevice(), /*keepFrames=*/1);
  for (int frame = 0; frame < 3; ++frame) {
    fg::Graph g;
    fg::BufferHandle values = addFill(g);
    if (frame == 0) {
      addImageReadback(g, addToImage(g, values, "toImage"));
    } else {
      g.addPass("keep", [&](fg::PassBuilder& b) { b.read(values, Access::StorageReadCompute); b.sideEffect(); },
                [](fg::PassContext&) {});
    }
    run(g, g.compile());
    EXPECT_EQ(pool_->bufferCount(), 1u) << "frame " << frame;
    EXPECT_EQ(pool_->imageCount(), frame < 2 ? 1u : 0u) << "frame " << frame;
  }
}

TEST_F(FramegraphRun, CubeTransientHasOneViewPerFace) {
  // Each face is cleared to its own value through its layer view (dynamic rendering), then
  // all six faces are copied out: a wrong or shared layer view gives wrong values.
  constexpr uint32_t kSize = 4, kFaceTexels = kSize * kSize;
  const fg::ImageDesc cube{VK_FORMAT_R32_SFLOAT, {kSize, kSize}, 6, 1, true};
  const fg::BufferDesc out{6 * kFaceTexels * sizeof(float)};
  ASSERT_LE(out.size, kValues.size);
  fg::Graph g;
  struct Faces { fg::ImageHandle cube; };
  std::vector<VkImageView> views;
  const Faces& faces = g.addPass<Faces>("faces",
      [&](fg::PassBuilder& b, Faces& d) { d.cube = b.write(b.create("cube", cube), Access::ColorAttachment); },
      [&](const Faces& d, fg::PassContext& pc) {
        views.push_back(pc.view(d.cube));
        for (uint32_t face = 0; face < 6; ++face) {
          VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
          color.imageView = pc.view(d.cube, face);
          color.imageLayout = fg::layoutOf(Access::ColorAttachment);
          color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
          color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
          color.clearValue.color = {{float(face + 1), 0, 0, 0}};
          VkRenderingInfo info{VK_STRUCTURE_TYPE_RENDERING_INFO};
          info.renderArea = {{0, 0}, {kSize, kSize}};
          info.layerCount = 1;
          info.colorAttachmentCount = 1;
          info.pColorAttachments = &color;
          ctx().fn().cmdBeginRendering(pc.cmd, &info);
          ctx().fn().cmdEndRendering(pc.cmd);
          views.push_back(color.imageView);
        }
      });
  fg::BufferHandle host = g.importBuffer("host", host_.buffer, out, Access::None, Access::HostRead);
  struct Copy { fg::ImageHandle in; fg::BufferHandle out; };
  g.addPass<Copy>("readback",
      [&](fg::PassBuilder& b, Copy& d) {
        d.in = b.read(faces.cube, Access::TransferSrc);
        d.out = b.write(host, Access::TransferDst);
      },
      [&](const Copy& d, fg::PassContext& pc) {
        VkBufferImageCopy region{};
        region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 6};
        region.imageExtent = {kSize, kSize, 1};
        vkCmdCopyImageToBuffer(pc.cmd, pc.image(d.in), fg::layoutOf(Access::TransferSrc),
                               pc.buffer(d.out), 1, &region);
      });
  run(g, g.compile());
  ASSERT_EQ(views.size(), 7u);
  for (size_t i = 0; i < views.size(); ++i)
    for (size_t j = 0; j < i; ++j) EXPECT_NE(views[i], views[j]) << i << " " << j;
  std::vector<float> got = hostValues();
  for (uint32_t face = 0; face < 6; ++face)
    for (uint32_t t = 0; t < kFaceTexels; ++t)
      ASSERT_EQ(got[face * kFaceTexels + t], float(face + 1)) << "face " << face;
}

TEST_F(FramegraphRun, TransferOnlyImageNeedsNoView) {
  fg::Graph g;
  struct Fill { fg::ImageHandle img; };
  const Fill& fill = g.addPass<Fill>("clear",
      [&](fg::PassBuilder& b, Fill& d) { d.img = b.write(b.create("img", kImage), Access::TransferDst); },
      [](const Fill& d, fg::PassContext& pc) {
        VkClearColorValue value{{7.0f, 0, 0, 0}};
        VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        vkCmdClearColorImage(pc.cmd, pc.image(d.img), fg::layoutOf(Access::TransferDst), &value, 1, &range);
      });
  addImageReadback(g, fill.img);
  run(g, g.compile());
  for (float v : hostValues()) ASSERT_EQ(v, 7.0f);
}

}  // namespace
