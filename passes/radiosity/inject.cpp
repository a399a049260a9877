#include "passes/radiosity/inject.h"

#include <cstring>

#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_inject_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

InjectPass::InjectPass(const vk::Context& ctx, const bake::PatchSet& ps) : ctx_(ctx) {
  n_ = uint32_t(ps.size());
  samplesPerPatch_ = ps.samplesPerPatch;
  if (samplesPerPatch_ == 0 || ps.samples.size() != size_t(n_) * samplesPerPatch_)
    throw Error("radiosity: the bake's light-injection samples do not match its patches");
  if (samplesPerPatch_ > gi::kGroup)
    throw Error("radiosity: " + std::to_string(samplesPerPatch_) + " light-injection samples per patch (at most " +
                std::to_string(gi::kGroup) + ")");
  std::vector<gpu::GiSample> samples(ps.samples.size());
  for (size_t i = 0; i < samples.size(); ++i)
    samples[i] = {glm::vec4(ps.samples[i].position, 1), glm::vec4(ps.samples[i].normal, 0)};
  samples_ = gi::uploadBuffer(ctx, samples, "gi samples");
  uniforms_ = vk::Buffer(ctx, sizeof(gpu::FrameUniforms), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                         vk::MemoryUse::HostVisible, "gi frame uniforms");
  pipeline_ = vk::createComputePipeline(ctx, spv_gi_inject_comp, "gi inject");
  shadowSampler_ = vk::createSampler(ctx, VK_FILTER_LINEAR, VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE, true);
}

InjectPass::~InjectPass() { vkDestroySampler(ctx_.device(), shadowSampler_, nullptr); }

VkDeviceSize InjectPass::bytes() const { return gi::bytesOf({&uniforms_, &samples_}); }

InjectPass::Targets InjectPass::addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame,
                                           const ShadowMapsOutput& shadows, fg::BufferHandle patches,
                                           const Targets& targets) {
  std::memcpy(uniforms_.mapped, &frame, sizeof(frame));
  const fg::BufferHandle ubo = gi::import(graph, "gi frame uniforms", uniforms_);
  const fg::BufferHandle samples = gi::import(graph, "gi samples", samples_);
  const bool scaled = targets.x.valid(), perSample = targets.sampleB0.valid();
  struct Inject {
    fg::BufferHandle ubo, patches, samples, b0, columns, x, b0s;
    fg::ImageHandle cubes, maps;
  };
  const auto& inject = graph.addPass<Inject>(
      "gi inject",
      [&](fg::PassBuilder& b, Inject& d) {
        d.ubo = b.read(ubo, fg::Access::UniformBuffer);
        d.cubes = b.read(shadows.cubes, fg::Access::SampledCompute);
        d.maps = b.read(shadows.maps, fg::Access::SampledCompute);
        d.patches = b.read(patches, fg::Access::StorageReadCompute);
        d.samples = b.read(samples, fg::Access::StorageReadCompute);
        d.b0 = b.write(targets.b0, fg::Access::StorageWriteCompute);
        if (scaled) {
          d.columns = b.read(targets.columnColours, fg::Access::StorageReadCompute);
          d.x = b.write(targets.x, fg::Access::StorageWriteCompute);
        }
        if (perSample) d.b0s = b.write(targets.sampleB0, fg::Access::StorageWriteCompute);
      },
      [this, scaled, perSample](const Inject& d, fg::PassContext& pc) {
        vk::DescriptorWrites w;
        w.buffer(0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, pc.buffer(d.ubo))
            .image(1, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pc.view(d.cubes),
                   VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, shadowSampler_)
            .image(2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pc.view(d.maps),
                   VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, shadowSampler_);
        // Without x (counts.w bit 1 clear) the shader reads and writes neither: bindings 6 and
        // 7 get buffers the pass already declares; without sample B0 (bit 2) binding 8.
        gi::storageBuffers(w, 3,
                           {pc.buffer(d.patches), pc.buffer(d.samples), pc.buffer(d.b0),
                            pc.buffer(scaled ? d.columns : d.patches), pc.buffer(scaled ? d.x : d.b0),
                            pc.buffer(perSample ? d.b0s : d.b0)});
        gpu::GiPush push{};
        const uint32_t perGroup = gi::kGroup / samplesPerPatch_;  // whole patches per workgroup
        push.counts = glm::uvec4(n_, samplesPerPatch_, perGroup, (scaled ? 1u : 0u) | (perSample ? 2u : 0u));
        gi::dispatch(ctx_, pc.cmd, pipeline_, w, push, (n_ + perGroup - 1) / perGroup);
      });
  Targets out;
  out.b0 = inject.b0;
  out.columnColours = targets.columnColours;
  out.x = inject.x;
  out.sampleB0 = inject.b0s;
  return out;
}

}  // namespace bounce::passes
