#include "passes/radiosity/first_bounce.h"

#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_first_bounce_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

FirstBounce::FirstBounce(const vk::Context& ctx, const bake::Bake& bake, const vk::Buffer& b0,
                         const vk::BindingLimits& limits)
    : ctx_(ctx) {
  const uint32_t n = uint32_t(bake.patches.size()), samplesPerPatch = bake.patches.samplesPerPatch;
  senderSamples_ = !bake.senderFormFactors.rowStart.empty();
  if (senderSamples_) {
    const bake::SparseMatrix& Fs = bake.senderFormFactors;
    if (Fs.rows != n || Fs.cols != uint64_t(n) * samplesPerPatch)
      throw Error("radiosity: the bake's sender-sample form factors do not match its patches");
    limits.requireTexelElements(Fs.cols, "radiosity: the sender samples");
    sampleCount_ = Fs.cols;
    sampleB0_ = gi::zeroedBuffer(ctx, VkDeviceSize(Fs.cols) * 16, "gi primary radiosity samples",
                                 VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    inputView_ = vk::BufferView(ctx, sampleB0_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT);
  } else {
    inputView_ = vk::BufferView(ctx, b0.buffer, VK_FORMAT_R32G32B32A32_SFLOAT);
  }
  rows_ = SparseRows::formFactors(ctx, senderSamples_ ? bake.senderFormFactors : bake.formFactors, n,
                                  uint64_t(n) * std::max(1u, samplesPerPatch), limits,
                                  {"gi form factor rows", "gi form factors"});
  pipeline_ = vk::createComputePipeline(ctx, spv_gi_first_bounce_comp, "gi first bounce");
}

fg::BufferHandle FirstBounce::importSampleB0(fg::Graph& graph) const {
  return gi::import(graph, "gi primary radiosity samples", sampleB0_);
}

std::vector<glm::vec3> FirstBounce::readSampleB0() const {
  return senderSamples_ ? gi::readVec3(sampleB0_, sampleCount_) : std::vector<glm::vec3>{};
}

VkDeviceSize FirstBounce::bytes() const { return rows_.bytes() + gi::bytesOf({&sampleB0_}); }

fg::BufferHandle FirstBounce::addToGraph(fg::Graph& graph, fg::BufferHandle input, fg::BufferHandle h) {
  struct First {
    fg::BufferHandle starts, f, input, h;
  };
  const fg::BufferHandle starts = rows_.importStarts(graph), F = rows_.importEntries(graph);
  const auto& pass = graph.addPass<First>(
      "gi first bounce",
      [&](fg::PassBuilder& b, First& d) {
        d.starts = b.read(starts, fg::Access::StorageReadCompute);
        d.f = b.read(F, fg::Access::TexelReadCompute);
        d.input = b.read(input, fg::Access::TexelReadCompute);
        d.h = b.write(h, fg::Access::StorageReadWriteCompute);  // H += F B0
      },
      [this](const First& d, fg::PassContext& pc) {
        const VkDescriptorType S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, T = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
        for (size_t i = 0; i < rows_.chunks().size(); ++i) {
          const vk::UnitChunk& c = rows_.chunks()[i];
          vk::DescriptorWrites w;
          w.buffer(0, S, pc.buffer(d.starts))
              .texelBuffer(1, T, rows_.view(i))
              .texelBuffer(2, T, inputView_.view)  // d.input's buffer
              .buffer(3, S, pc.buffer(d.h));
          gpu::GiPush push{};
          push.counts = glm::uvec4(c.count, c.first, uint32_t(c.windows[0].firstElement), 0);
          gi::dispatch(ctx_, pc.cmd, pipeline_, w, push, gi::groups(c.count));
        }
      });
  return pass.h;
}

}  // namespace bounce::passes
