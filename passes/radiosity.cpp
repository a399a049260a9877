#include "passes/radiosity.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_bounce_comp.spv.h"
#include "gi_bounce_sparse_comp.spv.h"
#include "gi_first_bounce_comp.spv.h"
#include "gi_gather_comp.spv.h"
#include "gi_gather_dense_comp.spv.h"
#include "gi_gather_wide_comp.spv.h"
#include "gi_inject_comp.spv.h"
#include "gi_spread_comp.spv.h"
#include "gi_spread_wide_comp.spv.h"
#include "gi_temporal_comp.spv.h"
#include "gi_temporal_prep_comp.spv.h"
#include "gi_radiosity_comp.spv.h"
#include "gi_vertex_gather_comp.spv.h"

namespace bounce::passes {
namespace {

constexpr uint32_t kGroup = 64;
// gi_gather.glsl: rows per invocation of the compressed gather (block sizes are multiples), the
// invocations of a workgroup, and the largest x its uniform-buffer variant reads (64 KiB, the
// least maxUniformBufferRange Vulkan guarantees is 16 KiB: checked at construction).
constexpr uint32_t kGatherRows = 8, kGatherGroup = 16, kGatherUniformX = 4096;
constexpr VkBufferUsageFlags kStorage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;

uint32_t groups(uint32_t n) { return (n + kGroup - 1) / kGroup; }

template <class T>
vk::Buffer storage(const vk::Context& ctx, const std::vector<T>& data, const char* name,
                   VkBufferUsageFlags extraUsage = 0) {
  vk::Buffer b(ctx, std::max<VkDeviceSize>(data.size() * sizeof(T), 16), kStorage | extraUsage,
               vk::MemoryUse::DeviceLocal, name);
  b.upload(data.data(), data.size() * sizeof(T));
  return b;
}

vk::Buffer zeroed(const vk::Context& ctx, VkDeviceSize bytes, const char* name, VkBufferUsageFlags extraUsage = 0) {
  std::vector<uint8_t> zeros(bytes, 0);
  return storage(ctx, zeros, name, extraUsage);
}

std::vector<vk::Binding> computeBindings(std::initializer_list<VkDescriptorType> types) {
  std::vector<vk::Binding> b;
  uint32_t i = 0;
  for (VkDescriptorType t : types) b.push_back({i++, t, VK_SHADER_STAGE_COMPUTE_BIT});
  return b;
}

void pushConstants(VkCommandBuffer cmd, const vk::Pipeline& p, const gpu::GiPush& push) {
  vkCmdPushConstants(cmd, p.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
}

// A zeroed vec4-per-patch buffer that a shader reads as a uniform buffer (all 64 KiB of its
// array bound: on lavapipe a uniform load at differing addresses is a gather, a storage load
// a loop over the SIMD lanes) where `rows` fit, else as a storage buffer (plus `otherwise`,
// e.g. texel-buffer use); `uniform` says which.
vk::Buffer patchVectorBuffer(const vk::Context& ctx, uint32_t rows, bool& uniform, const char* name,
                             VkBufferUsageFlags otherwise = 0) {
  uniform = rows <= kGatherUniformX && ctx.properties().limits.maxUniformBufferRange >= kGatherUniformX * 16;
  const VkDeviceSize bytes = uniform ? kGatherUniformX * 16 : VkDeviceSize(rows) * 16;
  return zeroed(ctx, bytes, name, uniform ? VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT : otherwise);
}

std::vector<glm::vec3> readVec4(const vk::Buffer& b, uint32_t n) {
  std::vector<glm::vec4> v(n);
  b.download(v.data(), VkDeviceSize(n) * sizeof(glm::vec4));
  std::vector<glm::vec3> out(n);
  for (uint32_t i = 0; i < n; ++i) out[i] = glm::vec3(v[i]);
  return out;
}

}  // namespace

RadiosityPasses::RadiosityPasses(const vk::Context& ctx, const bake::Bake& bake, uint32_t renderVertexCount,
                                 const RadiosityOptions& options)
    : ctx_(ctx), options_(options) {
  const bake::PatchSet& ps = bake.patches;
  n_ = uint32_t(ps.size());
  if (n_ == 0) throw Error("radiosity: the bake has no patches");
  if (ps.vertexWeights.size() != renderVertexCount)
    throw Error("radiosity: the bake maps " + std::to_string(ps.vertexWeights.size()) +
                " render vertices, the scene has " + std::to_string(renderVertexCount) + " (stale bake)");
  if (ps.samplesPerPatch == 0 || ps.samples.size() != size_t(n_) * ps.samplesPerPatch)
    throw Error("radiosity: the bake's light-injection samples do not match its patches");
  vertices_ = renderVertexCount;
  samplesPerPatch_ = ps.samplesPerPatch;
  if (samplesPerPatch_ > kGroup)
    throw Error("radiosity: " + std::to_string(samplesPerPatch_) + " light-injection samples per patch (at most " +
                std::to_string(kGroup) + ")");
  maxRange_ = std::min<VkDeviceSize>(ctx.properties().limits.maxStorageBufferRange, 1ull << 31);
  if (options_.maxBindingBytes) maxRange_ = std::min<VkDeviceSize>(maxRange_, options_.maxBindingBytes);
  padded_ = (n_ + 63) / 64 * 64;

  // Patch data, samples and vertex weights.
  std::vector<gpu::GiPatch> patches(n_);
  for (uint32_t i = 0; i < n_; ++i)
    patches[i] = {glm::vec4(ps.patches[i].albedo, 0), glm::vec4(ps.patches[i].emission, 0)};
  patches_ = storage(ctx, patches, "gi patches");
  std::vector<gpu::GiSample> samples(ps.samples.size());
  for (size_t i = 0; i < samples.size(); ++i)
    samples[i] = {glm::vec4(ps.samples[i].position, 1), glm::vec4(ps.samples[i].normal, 0)};
  samples_ = storage(ctx, samples, "gi samples");
  std::vector<gpu::GiVertexWeights> weights(vertices_);
  for (uint32_t v = 0; v < vertices_; ++v) {
    const bake::VertexPatchWeights& w = ps.vertexWeights[v];
    for (int k = 0; k < 4; ++k) {
      if (w.patch[k] >= n_) throw Error("radiosity: vertex " + std::to_string(v) + " names patch " +
                                        std::to_string(w.patch[k]) + " of " + std::to_string(n_));
      weights[v].patches[k] = w.patch[k];
      weights[v].weights[k] = w.weight[k];
    }
  }
  weights_ = storage(ctx, weights, "gi vertex weights");
  uniforms_ = vk::Buffer(ctx, sizeof(gpu::FrameUniforms), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                         vk::MemoryUse::HostVisible, "gi frame uniforms");

  // The operator.
  uint32_t rowsForB0 = padded_;
  if (options_.method == GiMethod::Temporal) {
    if (bake.params.compression == bake::Compression::None)
      throw Error("radiosity: temporal GI samples the compressed matrix; this bake's matrix is uncompressed "
                  "(bake with compression block16 or block8)");
    const bake::CompressedMatrix& m = bake.matrix;
    if (m.n != n_) throw Error("radiosity: the bake's compressed matrix does not match its patches");
    if (bake.aliasTables.empty()) {
      // A bake made without tables (e.g. by hand): build them now.
      const bake::RowAliasTables tables = bake::buildRowAliasTables(m);
      temporal_ = std::make_unique<TemporalGather>(ctx, m, tables, options_.temporal);
    } else {
      temporal_ = std::make_unique<TemporalGather>(ctx, m, bake.aliasTables, options_.temporal);
    }
    rowsForB0 = temporal_->paddedCount();
  } else if (options_.method == GiMethod::MultiBounce) {
    if (bake.params.compression != bake::Compression::None) {
      const bake::CompressedMatrix& m = bake.matrix;
      if (m.n != n_ || m.blockRowStart.size() != m.blockRows + 1 || m.blockData.size() != m.blockCount() * m.wordsPerBlock())
        throw Error("radiosity: the bake's compressed matrix does not match its patches");
      compressed_ = true;
      blockSize_ = m.blockSize;
      if (blockSize_ == 0 || blockSize_ % kGatherRows != 0)
        throw Error("radiosity: block size " + std::to_string(blockSize_) + " of the compressed matrix is not a multiple of " +
                    std::to_string(kGatherRows));
      globalScale_ = m.globalScale;
      blockRowStart_ = storage(ctx, m.blockRowStart, "gi matrix block rows");
      blockColumn_ = storage(ctx, m.blockColumn, "gi matrix block columns");
      {
        // Each block on 16 bytes for the gather's uvec4 loads: its 3 header words, a zero, the
        // codes (B * B / 4 words, a multiple of 4 for B a multiple of 8), the chroma words
        // (B / 4) padded to 4.
        const size_t W = m.wordsPerBlock(), gpuW = bake::gpuWordsPerBlock(m.blockSize),
                     codes = m.blockSize * m.blockSize / 4;
        std::vector<uint32_t> data(m.blockCount() * gpuW, 0);
        for (size_t b = 0; b < m.blockCount(); ++b) {
          std::copy_n(m.blockData.begin() + b * W, 3, data.begin() + b * gpuW);
          std::copy_n(m.blockData.begin() + b * W + 3, codes, data.begin() + b * gpuW + 4);
          std::copy_n(m.blockData.begin() + b * W + m.chromaWord(), m.blockSize / 4, data.begin() + b * gpuW + 4 + codes);
        }
        blockData_ = storage(ctx, data, "gi matrix blocks", VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
      }
      if (m.rowColour.size() != size_t(n_) * 4 || m.columnColour.size() != size_t(n_) * 4)
        throw Error("radiosity: the bake's compressed matrix lacks its colour factors");
      rowColour_ = storage(ctx, m.rowColour, "gi matrix row colours");
      // Padded like B0: the last block's padding columns read factor 0.
      std::vector<float> columns(size_t(std::max(padded_, m.blockRows * m.blockSize)) * 4, 0.0f);
      std::copy(m.columnColour.begin(), m.columnColour.end(), columns.begin());
      columnColour_ = storage(ctx, columns, "gi matrix column colours");
      // x for the gather: a uniform buffer where it fits, else read through a texel buffer.
      const uint32_t xRows = uint32_t(columns.size() / 4);
      scaled_ = patchVectorBuffer(ctx, xRows, uniformX_, "gi scaled primary radiosity",
                                  VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
      if (!uniformX_) {
        if (xRows > ctx.properties().limits.maxTexelBufferElements)
          throw Error("radiosity: " + std::to_string(xRows) + " patches exceed the device's texel buffer size");
        scaledView_ = texelView(ctx, scaled_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT, 0, scaled_.size);
      }
      rowsForB0 = std::max(rowsForB0, m.blockRows * m.blockSize);
      // Chunks of whole block rows whose data fits one texel buffer view (offset aligned down),
      // each with its RGBA32UI view.
      const VkDeviceSize align = std::max<VkDeviceSize>(ctx.properties().limits.minTexelBufferOffsetAlignment, 16);
      VkDeviceSize maxView =
          std::min<VkDeviceSize>(VkDeviceSize(ctx.properties().limits.maxTexelBufferElements) * 16, 1ull << 31);
      if (options_.maxBindingBytes) maxView = std::min<VkDeviceSize>(maxView, options_.maxBindingBytes);
      const uint64_t W = bake::gpuWordsPerBlock(m.blockSize);  // as laid out above
      uint32_t br = 0;
      while (br < m.blockRows) {
        const VkDeviceSize start = VkDeviceSize(m.blockRowStart[br]) * W * 4 / align * align;
        uint32_t end = br + 1;
        while (end < m.blockRows && VkDeviceSize(m.blockRowStart[end + 1]) * W * 4 - start <= maxView) ++end;
        Chunk c;
        c.firstRow = br * m.blockSize;
        c.rows = std::min(end * m.blockSize, n_) - c.firstRow;
        c.offset = start;
        c.range = std::max<VkDeviceSize>(VkDeviceSize(m.blockRowStart[end]) * W * 4 - start, 16);
        if (c.range > maxView) throw Error("radiosity: one block row of the matrix exceeds the device's texel buffer size");
        c.firstWord = uint32_t(start / 16);  // in uvec4 (start is a multiple of 16)
        chunks_.push_back(c);
        br = end;
      }
      dataViews_ = chunkViews(ctx, chunks_, blockData_, VK_FORMAT_R32G32B32A32_UINT);
      gather_ = vk::createComputePipeline(
          ctx, uniformX_ ? std::span<const uint32_t>(spv_gi_gather_comp) : std::span<const uint32_t>(spv_gi_gather_wide_comp),
          computeBindings({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                           VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                           uniformX_ ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                           VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
          sizeof(gpu::GiPush), "gi gather");
    } else {
      const bake::DenseRGB& m = bake.dense;
      if (m.n != n_) throw Error("radiosity: the bake's matrix does not match its patches");
      for (int c = 0; c < 3; ++c) {
        std::vector<float> rows(size_t(n_) * padded_, 0.0f);
        for (uint32_t i = 0; i < n_; ++i)
          std::memcpy(&rows[size_t(i) * padded_], &m.channel[c][size_t(i) * n_], n_ * sizeof(float));
        dense_[c] = storage(ctx, rows, c == 0 ? "gi matrix r" : c == 1 ? "gi matrix g" : "gi matrix b");
      }
      chunks_ = rowChunks(padded_ * 4);
      gatherDense_ = vk::createComputePipeline(
          ctx, spv_gi_gather_dense_comp,
          computeBindings({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                           VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                           VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
          sizeof(gpu::GiPush), "gi gather dense");
    }
  } else {
    if (options_.iterativeBounces < 1 || options_.iterativeBounces > bake::kMaxBounces)
      throw Error("radiosity: iterative bounces " + std::to_string(options_.iterativeBounces) + " outside 1..16");
    const bake::SparseMatrix& F = bake.formFactors;
    if (F.rows != n_ || F.rowStart.size() != size_t(n_) + 1)
      throw Error("radiosity: the bake's form factors do not match its patches");
    if (options_.iterativeSparse) {
      uploadFormFactors(ctx, F);
      bounceSparse_ = vk::createComputePipeline(
          ctx, spv_gi_bounce_sparse_comp,
          computeBindings({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                           VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                           VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                           VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
          sizeof(gpu::GiPush), "gi bounce");
    } else {
      std::vector<float> rows(size_t(n_) * padded_, 0.0f);
      for (uint32_t i = 0; i < n_; ++i)
        for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) rows[size_t(i) * padded_ + F.column[k]] = F.value[k];
      // F, B_in and B0 through texel buffers (gi_bounce.comp): one RGBA32F view per row chunk.
      dense_[0] = storage(ctx, rows, "gi form factors", VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
      chunks_ = rowChunks(padded_ * 4);
      const VkDeviceSize maxView = VkDeviceSize(ctx.properties().limits.maxTexelBufferElements) * 16;
      for (const Chunk& c : chunks_)
        if (c.range > maxView) throw Error("radiosity: a row chunk of the form factors exceeds the device's texel buffer size");
      dataViews_ = chunkViews(ctx, chunks_, dense_[0], VK_FORMAT_R32G32B32A32_SFLOAT);
      bounce_ = vk::createComputePipeline(
          ctx, spv_gi_bounce_comp,
          computeBindings({VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                           VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                           VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
          sizeof(gpu::GiPush), "gi bounce");
    }
    if (padded_ > ctx.properties().limits.maxTexelBufferElements)
      throw Error("radiosity: " + std::to_string(padded_) + " patches exceed the device's texel buffer size");
    for (int k = 0; k < 2; ++k) {
      ping_[k] = zeroed(ctx, VkDeviceSize(padded_) * 16, k ? "gi bounce b" : "gi bounce a",
                        VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
      pingViews_[k] = texelView(ctx, ping_[k].buffer, VK_FORMAT_R32G32B32A32_SFLOAT, 0, ping_[k].size);
    }
  }
  // A compressed matrix without its first bounce (its blocks encode T - F): gi first bounce
  // adds F B0 from F's non-zeros after the gather or the temporal estimate.
  if (options_.method != GiMethod::Iterative && bake.params.compression != bake::Compression::None &&
      bake.matrix.firstBounceSeparate) {
    firstBounceSeparate_ = true;
    // With sender samples the first bounce's columns are (patch, sample) pairs and its input
    // each sample's own B0, which gi inject then writes too.
    senderSamples_ = !bake.senderFormFactors.rowStart.empty();
    if (senderSamples_) {
      const bake::SparseMatrix& Fs = bake.senderFormFactors;
      if (Fs.rows != n_ || Fs.cols != uint64_t(n_) * samplesPerPatch_)
        throw Error("radiosity: the bake's sender-sample form factors do not match its patches");
      if (Fs.cols > ctx.properties().limits.maxTexelBufferElements)
        throw Error("radiosity: " + std::to_string(Fs.cols) + " sender samples exceed the device's texel buffer size");
      primarySamples_ = zeroed(ctx, VkDeviceSize(Fs.cols) * 16, "gi primary radiosity samples",
                               VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
      primarySamplesView_ = texelView(ctx, primarySamples_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT, 0, primarySamples_.size);
    }
    uploadFormFactors(ctx, senderSamples_ ? bake.senderFormFactors : bake.formFactors);
    firstBounce_ = vk::createComputePipeline(
        ctx, spv_gi_first_bounce_comp,
        computeBindings({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                         VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
        sizeof(gpu::GiPush), "gi first bounce");
  }
  primary_ = zeroed(ctx, VkDeviceSize(rowsForB0) * 16, "gi primary radiosity", VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  if (options_.method == GiMethod::Iterative || firstBounceSeparate_)
    primaryView_ = texelView(ctx, primary_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT, 0, primary_.size);
  // H: the spread reads it from a uniform buffer (all 64 KiB of the shader's array) where it fits.
  irradiance_ = patchVectorBuffer(ctx, padded_, uniformH_, "gi patch irradiance");

  inject_ = vk::createComputePipeline(
      ctx, spv_gi_inject_comp,
      computeBindings({VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
                       VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
      sizeof(gpu::GiPush), "gi inject");
  spread_ = vk::createComputePipeline(
      ctx, uniformH_ ? std::span<const uint32_t>(spv_gi_spread_comp) : std::span<const uint32_t>(spv_gi_spread_wide_comp),
      computeBindings({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                       uniformH_ ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
      sizeof(gpu::GiPush), "gi spread");
  shadowSampler_ = vk::createSampler(ctx, VK_FILTER_LINEAR, VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE, true);

  // The vertex gather (when the bake has one) replaces the spread: rows of one word per entry.
  const bake::SparseMatrix& G = bake.vertexGather;
  if (G.rows != 0) {
    const uint32_t rays = bake.params.vertexGather.rays;
    if (G.rows != vertices_ || G.cols != n_ || G.rowStart.size() != size_t(vertices_) + 1 ||
        G.column.size() != G.value.size() || G.rowStart.back() != G.value.size())
      throw Error("radiosity: the bake's vertex gather does not match its render vertices and patches");
    if (rays < bake::kMinVertexGatherRays || rays > bake::kMaxVertexGatherRays ||
        n_ > (1u << bake::kVertexGatherPatchBits))
      throw Error("radiosity: a vertex gather of " + std::to_string(rays) + " rays for " + std::to_string(n_) +
                  " patches does not fit its 22-bit patch and 10-bit count entries");
    vertexChunks_ = sparseRowChunks(G.rowStart, 4, "vertex gather");
    std::vector<uint32_t> starts(G.rowStart.begin(), G.rowStart.end());
    std::vector<uint32_t> entries(std::max<size_t>(G.value.size(), 1), 0);
    for (size_t k = 0; k < G.value.size(); ++k) {
      const uint32_t count = uint32_t(std::lround(double(G.value[k]) * rays));
      entries[k] = G.column[k] | (std::min(count, bake::kMaxVertexGatherRays) << bake::kVertexGatherPatchBits);
    }
    vertexGatherStart_ = storage(ctx, starts, "gi vertex gather rows");
    vertexGatherEntries_ =
        storage(ctx, entries, "gi vertex gather entries", VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    vertexGatherScale_ = 1.0f / float(rays);
    const VkPhysicalDeviceLimits& lim = ctx.properties().limits;
    if (padded_ > lim.maxTexelBufferElements)
      throw Error("radiosity: " + std::to_string(padded_) + " patches exceed the device's texel buffer size (" +
                  std::to_string(lim.maxTexelBufferElements) + " elements)");
    radiosity_ = zeroed(ctx, VkDeviceSize(padded_) * 16, "gi patch radiosity", VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    radiosityView_ = texelView(ctx, radiosity_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT, 0, radiosity_.size);
    entryViews_ = chunkViews(ctx, vertexChunks_, vertexGatherEntries_, VK_FORMAT_R32_UINT);
    radiosityPipe_ = vk::createComputePipeline(
        ctx, spv_gi_radiosity_comp,
        computeBindings({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                         VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
        sizeof(gpu::GiPush), "gi radiosity");
    vertexGather_ = vk::createComputePipeline(
        ctx, spv_gi_vertex_gather_comp,
        computeBindings({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                         VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}),
        sizeof(gpu::GiPush), "gi vertex gather");
  }
}

void RadiosityPasses::uploadFormFactors(const vk::Context& ctx, const bake::SparseMatrix& F) {
  if (F.rows != n_ || F.rowStart.size() != size_t(n_) + 1 || F.column.size() != F.value.size() ||
      F.rowStart.back() != F.value.size() || F.value.size() > std::numeric_limits<uint32_t>::max())
    throw Error("radiosity: the bake's form factors have inconsistent sparse rows");
  if (F.cols > uint64_t(n_) * std::max(1u, samplesPerPatch_))
    throw Error("radiosity: form factors of " + std::to_string(F.cols) + " columns for " + std::to_string(n_) + " patches");
  std::vector<uint32_t> entries(std::max<size_t>(2 * F.value.size(), 2), 0);
  for (size_t k = 0; k < F.value.size(); ++k) {
    if (F.column[k] >= F.cols)
      throw Error("radiosity: a form factor in column " + std::to_string(F.column[k]) + " of " + std::to_string(F.cols));
    entries[2 * k] = F.column[k];
    std::memcpy(&entries[2 * k + 1], &F.value[k], 4);
  }
  formFactorEntries_ = storage(ctx, entries, "gi form factors", VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  formFactorRows_ = storage(ctx, std::vector<uint32_t>(F.rowStart.begin(), F.rowStart.end()), "gi form factor rows");
  formFactorChunks_ = sparseRowChunks(F.rowStart, 8, "form factors");
  formFactorViews_ = chunkViews(ctx, formFactorChunks_, formFactorEntries_, VK_FORMAT_R32G32_UINT);
}

GiChoice chooseGi(const bake::Bake& bake) {
  GiChoice c;
  // With sender samples the first bounce reads their columns in place of F's.
  const bake::SparseMatrix& first = bake.senderFormFactors.rowStart.empty() ? bake.formFactors : bake.senderFormFactors;
  c.gatherBytes = bake.params.compression == bake::Compression::None ? bake.dense.bytes()
                                                                     : bake::storedBytes(bake.matrix, first);
  const int K = bake.params.bounces;
  if (K == bake::kInfiniteBounces || K < 1) return c;
  c.sparseBytes = uint64_t(K) * bake.formFactors.nonZeros() * 8;
  if (c.sparseBytes < c.gatherBytes) {
    c.method = GiMethod::Iterative;
    c.iterativeSparse = true;
    c.iterativeBounces = K;
  }
  return c;
}

VkBufferView RadiosityPasses::texelView(const vk::Context& ctx, VkBuffer buffer, VkFormat format, VkDeviceSize offset,
                                        VkDeviceSize range) {
  VkBufferViewCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  ci.buffer = buffer;
  ci.format = format;
  ci.offset = offset;
  ci.range = range;
  VkBufferView v = VK_NULL_HANDLE;
  if (vkCreateBufferView(ctx.device(), &ci, nullptr, &v) != VK_SUCCESS)
    throw Error("radiosity: cannot create a texel buffer view");
  bufferViews_.push_back(v);
  return v;
}

std::vector<VkBufferView> RadiosityPasses::chunkViews(const vk::Context& ctx, const std::vector<Chunk>& chunks,
                                                      const vk::Buffer& b, VkFormat format) {
  std::vector<VkBufferView> views;
  for (const Chunk& c : chunks)
    views.push_back(texelView(ctx, b.buffer, format, c.offset, std::min<VkDeviceSize>(c.range, b.size - c.offset)));
  return views;
}

RadiosityPasses::~RadiosityPasses() {
  vkDestroySampler(ctx_.device(), shadowSampler_, nullptr);
  for (VkBufferView v : bufferViews_) vkDestroyBufferView(ctx_.device(), v, nullptr);
}

std::vector<RadiosityPasses::Chunk> RadiosityPasses::sparseRowChunks(const std::vector<uint64_t>& rowStart,
                                                                     VkDeviceSize entryBytes, const char* what) const {
  const VkDeviceSize align =
      std::max<VkDeviceSize>(ctx_.properties().limits.minTexelBufferOffsetAlignment, entryBytes);
  VkDeviceSize maxView = std::min<VkDeviceSize>(
      VkDeviceSize(ctx_.properties().limits.maxTexelBufferElements) * entryBytes, maxRange_);
  if (options_.maxBindingBytes) maxView = std::min<VkDeviceSize>(maxView, options_.maxBindingBytes);
  const uint32_t rows = uint32_t(rowStart.size() - 1);
  std::vector<Chunk> chunks;
  for (uint32_t r0 = 0; r0 < rows;) {
    const VkDeviceSize start = VkDeviceSize(rowStart[r0]) * entryBytes / align * align;
    uint32_t r1 = r0 + 1;
    while (r1 < rows && VkDeviceSize(rowStart[r1 + 1]) * entryBytes - start <= maxView) ++r1;
    Chunk c;
    c.firstRow = r0;
    c.rows = r1 - r0;
    c.offset = start;
    c.range = std::max<VkDeviceSize>(VkDeviceSize(rowStart[r1]) * entryBytes - start, entryBytes);
    if (c.range > maxView)
      throw Error(std::string("radiosity: one row of the ") + what + " exceeds the device's texel buffer size");
    c.firstWord = uint32_t(start / entryBytes);
    chunks.push_back(c);
    r0 = r1;
  }
  return chunks;
}

std::vector<RadiosityPasses::Chunk> RadiosityPasses::rowChunks(uint32_t rowBytes) const {
  // Rows per binding: a multiple of 64 (offsets stay 256-byte aligned: rows are padded to 64).
  const uint64_t fit = maxRange_ / rowBytes / 64 * 64;
  if (fit == 0) throw Error("radiosity: one matrix row exceeds the device's storage binding size");
  std::vector<Chunk> chunks;
  for (uint32_t first = 0; first < n_; first += uint32_t(fit)) {
    Chunk c;
    c.firstRow = first;
    c.rows = uint32_t(std::min<uint64_t>(fit, n_ - first));
    c.offset = VkDeviceSize(first) * rowBytes;
    c.range = VkDeviceSize(c.rows) * rowBytes;
    chunks.push_back(c);
  }
  return chunks;
}

VkDeviceSize RadiosityPasses::bytes() const {
  VkDeviceSize total = 0;
  for (const vk::Buffer* b : {&uniforms_, &patches_, &samples_, &weights_, &primary_, &irradiance_, &ping_[0],
                              &ping_[1], &blockRowStart_, &blockColumn_, &blockData_, &rowColour_, &columnColour_, &scaled_, &dense_[0], &dense_[1],
                              &dense_[2], &formFactorRows_, &formFactorEntries_, &vertexGatherStart_, &vertexGatherEntries_, &radiosity_,
                              &primarySamples_})
    if (*b) total += b->size;
  if (temporal_) total += temporal_->bytes();
  return total;
}

uint32_t RadiosityPasses::settleFrames() const { return temporal_ ? temporal_->settleFrames() : 1; }

std::vector<glm::vec3> RadiosityPasses::readPrimary() const { return readVec4(primary_, n_); }
std::vector<glm::vec3> RadiosityPasses::readPrimarySamples() const {
  return senderSamples_ ? readVec4(primarySamples_, n_ * samplesPerPatch_) : std::vector<glm::vec3>{};
}
std::vector<glm::vec3> RadiosityPasses::readIrradiance() const { return readVec4(irradiance_, n_); }

fg::BufferHandle RadiosityPasses::addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame,
                                             const ShadowMapsOutput& shadows, fg::BufferHandle vertexIndirect) {
  std::memcpy(uniforms_.mapped, &frame, sizeof(frame));
  auto import = [&](const char* name, const vk::Buffer& b) { return graph.importBuffer(name, b.buffer, {b.size}); };
  const fg::BufferHandle ubo = import("gi frame uniforms", uniforms_);
  const fg::BufferHandle patches = import("gi patches", patches_);
  const fg::BufferHandle samples = import("gi samples", samples_);
  fg::BufferHandle b0 = import("gi primary radiosity", primary_);
  fg::BufferHandle h = import("gi patch irradiance", irradiance_);
  fg::BufferHandle b0s;  // each sample's B0, for the first bounce's sender samples
  if (senderSamples_) b0s = import("gi primary radiosity samples", primarySamples_);
  // The compressed gather's x = B0 * column colours, written by the injection too.
  fg::BufferHandle columns, x;
  if (compressed_) {
    columns = import("gi matrix column colours", columnColour_);
    x = import("gi scaled primary radiosity", scaled_);
  }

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
        d.b0 = b.write(b0, fg::Access::StorageWriteCompute);
        if (compressed_) {
          d.columns = b.read(columns, fg::Access::StorageReadCompute);
          d.x = b.write(x, fg::Access::StorageWriteCompute);
        }
        if (senderSamples_) d.b0s = b.write(b0s, fg::Access::StorageWriteCompute);
      },
      [this](const Inject& d, fg::PassContext& pc) {
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, inject_.pipeline);
        vk::DescriptorWrites()
            .buffer(0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, pc.buffer(d.ubo))
            .image(1, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pc.view(d.cubes),
                   VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, shadowSampler_)
            .image(2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, pc.view(d.maps),
                   VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, shadowSampler_)
            .buffer(3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.patches))
            .buffer(4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.samples))
            .buffer(5, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.b0))
            // Without x (counts.w = 0) the shader reads and writes neither: bindings 6 and 7 get
            // buffers the pass already declares.
            .buffer(6, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(compressed_ ? d.columns : d.patches))
            .buffer(7, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(compressed_ ? d.x : d.b0))
            // Without sender samples (counts.w bit 2 clear) binding 8 is not touched either.
            .buffer(8, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(senderSamples_ ? d.b0s : d.b0))
            .push(ctx_, pc.cmd, inject_);
        gpu::GiPush push{};
        const uint32_t perGroup = kGroup / samplesPerPatch_;  // whole patches per workgroup
        push.counts = glm::uvec4(n_, samplesPerPatch_, perGroup, (compressed_ ? 1u : 0u) | (senderSamples_ ? 2u : 0u));
        pushConstants(pc.cmd, inject_, push);
        vkCmdDispatch(pc.cmd, (n_ + perGroup - 1) / perGroup, 1, 1);
      });
  b0 = inject.b0;
  x = inject.x;
  if (senderSamples_) b0s = inject.b0s;

  if (temporal_)
    h = temporal_->addToGraph(graph, b0, h);
  else if (options_.method == GiMethod::MultiBounce)
    addGather(graph, compressed_ ? x : b0, h);
  else
    addBounces(graph, patches, b0, h);
  if (firstBounceSeparate_) addFirstBounce(graph, senderSamples_ ? b0s : b0, h);

  if (radiosity_) return addVertexGather(graph, b0, h, patches, vertexIndirect);

  const fg::BufferHandle weights = import("gi vertex weights", weights_);
  struct Spread {
    fg::BufferHandle weights, h, out;
  };
  const auto& spread = graph.addPass<Spread>(
      "gi spread",
      [&](fg::PassBuilder& b, Spread& d) {
        d.weights = b.read(weights, fg::Access::StorageReadCompute);
        d.h = b.read(h, uniformH_ ? fg::Access::UniformBuffer : fg::Access::StorageReadCompute);
        d.out = b.write(vertexIndirect, fg::Access::StorageWriteCompute);
      },
      [this](const Spread& d, fg::PassContext& pc) {
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, spread_.pipeline);
        vk::DescriptorWrites()
            .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.weights))
            .buffer(1, uniformH_ ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.h))
            .buffer(2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.out))
            .push(ctx_, pc.cmd, spread_);
        gpu::GiPush push{};
        push.counts = glm::uvec4(vertices_, 0, 0, 0);
        pushConstants(pc.cmd, spread_, push);
        vkCmdDispatch(pc.cmd, groups(vertices_), 1, 1);
      });
  return spread.out;
}

void RadiosityPasses::addGather(fg::Graph& graph, fg::BufferHandle x, fg::BufferHandle& h) {
  struct Gather {
    fg::BufferHandle m[3], colour, x, h;
  };
  fg::BufferHandle m[3], colour;
  if (compressed_) {
    m[0] = graph.importBuffer("gi matrix block rows", blockRowStart_.buffer, {blockRowStart_.size});
    m[1] = graph.importBuffer("gi matrix block columns", blockColumn_.buffer, {blockColumn_.size});
    m[2] = graph.importBuffer("gi matrix blocks", blockData_.buffer, {blockData_.size});
    colour = graph.importBuffer("gi matrix row colours", rowColour_.buffer, {rowColour_.size});
  } else {
    for (int c = 0; c < 3; ++c) m[c] = graph.importBuffer(c == 0 ? "gi matrix r" : c == 1 ? "gi matrix g" : "gi matrix b",
                                                         dense_[c].buffer, {dense_[c].size});
  }
  const auto& gather = graph.addPass<Gather>(
      "gi gather",
      [&](fg::PassBuilder& b, Gather& d) {
        for (int c = 0; c < 3; ++c)
          d.m[c] = b.read(m[c], compressed_ && c == 2 ? fg::Access::TexelReadCompute : fg::Access::StorageReadCompute);
        d.x = b.read(x, !compressed_ ? fg::Access::StorageReadCompute
                        : uniformX_  ? fg::Access::UniformBuffer
                                     : fg::Access::TexelReadCompute);
        if (compressed_) d.colour = b.read(colour, fg::Access::StorageReadCompute);
        d.h = b.write(h, fg::Access::StorageWriteCompute);
      },
      [this](const Gather& d, fg::PassContext& pc) {
        const vk::Pipeline& p = compressed_ ? gather_ : gatherDense_;
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
        for (const Chunk& c : chunks_) {
          vk::DescriptorWrites w;
          if (compressed_) {
            w.buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.m[0]))
                .buffer(1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.m[1]))
                .texelBuffer(2, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, dataViews_[&c - chunks_.data()])  // d.m[2]
                .buffer(5, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.colour));
          } else {
            for (uint32_t k = 0; k < 3; ++k)
              w.buffer(k, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.m[k]), c.offset, c.range);
          }
          if (!compressed_) w.buffer(3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.x));
          else if (uniformX_) w.buffer(3, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, pc.buffer(d.x));
          else w.texelBuffer(3, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, scaledView_);  // d.x's buffer
          w.buffer(4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.h))
              .push(ctx_, pc.cmd, p);
          gpu::GiPush push{};
          push.counts = compressed_ ? glm::uvec4(n_, blockSize_, c.firstRow, c.firstWord)
                                    : glm::uvec4(n_, padded_, c.firstRow, 0);
          push.scale = glm::vec4(globalScale_, 0, 0, 0);
          pushConstants(pc.cmd, p, push);
          if (compressed_) {
            const uint32_t invocations = (c.rows + blockSize_ - 1) / blockSize_ * (blockSize_ / kGatherRows);
            vkCmdDispatch(pc.cmd, (invocations + kGatherGroup - 1) / kGatherGroup, 1, 1);
          } else {
            vkCmdDispatch(pc.cmd, groups(c.rows), 1, 1);
          }
        }
      });
  h = gather.h;
}

fg::BufferHandle RadiosityPasses::addVertexGather(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h,
                                                 fg::BufferHandle patches, fg::BufferHandle vertexIndirect) {
  auto import = [&](const char* name, const vk::Buffer& b) { return graph.importBuffer(name, b.buffer, {b.size}); };
  struct Radiosity {
    fg::BufferHandle b0, h, patches, out;
  };
  const auto& rad = graph.addPass<Radiosity>(
      "gi radiosity",
      [&](fg::PassBuilder& b, Radiosity& d) {
        d.b0 = b.read(b0, fg::Access::StorageReadCompute);
        d.h = b.read(h, fg::Access::StorageReadCompute);
        d.patches = b.read(patches, fg::Access::StorageReadCompute);
        d.out = b.write(import("gi patch radiosity", radiosity_), fg::Access::StorageWriteCompute);
      },
      [this](const Radiosity& d, fg::PassContext& pc) {
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, radiosityPipe_.pipeline);
        vk::DescriptorWrites()
            .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.b0))
            .buffer(1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.h))
            .buffer(2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.patches))
            .buffer(3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.out))
            .push(ctx_, pc.cmd, radiosityPipe_);
        gpu::GiPush push{};
        push.counts = glm::uvec4(n_, padded_, 0, 0);
        pushConstants(pc.cmd, radiosityPipe_, push);
        vkCmdDispatch(pc.cmd, groups(padded_), 1, 1);
      });
  const fg::BufferHandle starts = import("gi vertex gather rows", vertexGatherStart_);
  const fg::BufferHandle entries = import("gi vertex gather entries", vertexGatherEntries_);
  struct Gather {
    fg::BufferHandle starts, entries, b, out;
  };
  const auto& gather = graph.addPass<Gather>(
      "gi vertex gather",
      [&](fg::PassBuilder& b, Gather& d) {
        d.starts = b.read(starts, fg::Access::StorageReadCompute);
        d.entries = b.read(entries, fg::Access::TexelReadCompute);
        d.b = b.read(rad.out, fg::Access::TexelReadCompute);
        d.out = b.write(vertexIndirect, fg::Access::StorageWriteCompute);
      },
      [this](const Gather& d, fg::PassContext& pc) {
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, vertexGather_.pipeline);
        for (size_t i = 0; i < vertexChunks_.size(); ++i) {
          const Chunk& c = vertexChunks_[i];
          // The entries and B through texel buffer views: the same buffers as d.entries, d.b.
          vk::DescriptorWrites()
              .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.starts))
              .texelBuffer(1, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, entryViews_[i])
              .texelBuffer(2, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, radiosityView_)
              .buffer(3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.out))
              .push(ctx_, pc.cmd, vertexGather_);
          gpu::GiPush push{};
          push.counts = glm::uvec4(c.rows, c.firstRow, c.firstWord, 0);
          push.scale = glm::vec4(vertexGatherScale_, 0, 0, 0);
          pushConstants(pc.cmd, vertexGather_, push);
          vkCmdDispatch(pc.cmd, groups(c.rows), 1, 1);
        }
      });
  return gather.out;
}

void RadiosityPasses::addBounces(fg::Graph& graph, fg::BufferHandle patches, fg::BufferHandle& b0,
                                 fg::BufferHandle& h) {
  const bool sparse = options_.iterativeSparse;
  const vk::Buffer& fBuffer = sparse ? formFactorEntries_ : dense_[0];
  const fg::BufferHandle F = graph.importBuffer("gi form factors", fBuffer.buffer, {fBuffer.size});
  const fg::BufferHandle starts =
      sparse ? graph.importBuffer("gi form factor rows", formFactorRows_.buffer, {formFactorRows_.size})
             : fg::BufferHandle{};
  fg::BufferHandle ping[2] = {graph.importBuffer("gi bounce a", ping_[0].buffer, {ping_[0].size}),
                              graph.importBuffer("gi bounce b", ping_[1].buffer, {ping_[1].size})};
  fg::BufferHandle in = b0;
  for (int k = 0; k < options_.iterativeBounces; ++k) {
    struct Bounce {
      fg::BufferHandle f, starts, in, b0, patches, out, h;
    };
    fg::BufferHandle& out = ping[k & 1];
    const auto& pass = graph.addPass<Bounce>(
        "gi bounce " + std::to_string(k + 1),
        [&](fg::PassBuilder& b, Bounce& d) {
          d.f = b.read(F, fg::Access::TexelReadCompute);
          if (options_.iterativeSparse) d.starts = b.read(starts, fg::Access::StorageReadCompute);
          d.b0 = b.read(b0, fg::Access::TexelReadCompute);
          d.in = k == 0 ? d.b0 : b.read(in, fg::Access::TexelReadCompute);  // bounce 1 starts from B0
          d.patches = b.read(patches, fg::Access::StorageReadCompute);
          d.out = b.write(out, fg::Access::StorageWriteCompute);
          d.h = b.write(h, fg::Access::StorageWriteCompute);
        },
        [this, k](const Bounce& d, fg::PassContext& pc) {
          const vk::Pipeline& pipe = options_.iterativeSparse ? bounceSparse_ : bounce_;
          vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipe.pipeline);
          // Views of d.f (per chunk), d.in (B0 or the other ping buffer) and d.b0; the sparse F
          // also binds its row starts first.
          const VkBufferView in = k == 0 ? primaryView_ : pingViews_[(k - 1) & 1];
          const uint32_t first = options_.iterativeSparse ? 1 : 0;
          const std::vector<Chunk>& chunks = options_.iterativeSparse ? formFactorChunks_ : chunks_;
          const std::vector<VkBufferView>& views = options_.iterativeSparse ? formFactorViews_ : dataViews_;
          for (const Chunk& c : chunks) {
            vk::DescriptorWrites writes;
            if (options_.iterativeSparse) writes.buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.starts));
            writes.texelBuffer(first, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, views[&c - chunks.data()])
                .texelBuffer(first + 1, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, in)
                .texelBuffer(first + 2, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, primaryView_)
                .buffer(first + 3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.patches))
                .buffer(first + 4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.out))
                .buffer(first + 5, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.h))
                .push(ctx_, pc.cmd, pipe);
            gpu::GiPush push{};
            push.counts = options_.iterativeSparse ? glm::uvec4(c.rows, c.firstRow, c.firstWord, 0)
                                                   : glm::uvec4(n_, padded_, c.firstRow, 0);
            pushConstants(pc.cmd, pipe, push);
            vkCmdDispatch(pc.cmd, groups(c.rows), 1, 1);
          }
        });
    out = pass.out;
    h = pass.h;
    in = out;
  }
}

void RadiosityPasses::addFirstBounce(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle& h) {
  struct First {
    fg::BufferHandle starts, f, b0, h;
  };
  const fg::BufferHandle starts =
      graph.importBuffer("gi form factor rows", formFactorRows_.buffer, {formFactorRows_.size});
  const fg::BufferHandle F = graph.importBuffer("gi form factors", formFactorEntries_.buffer, {formFactorEntries_.size});
  const auto& pass = graph.addPass<First>(
      "gi first bounce",
      [&](fg::PassBuilder& b, First& d) {
        d.starts = b.read(starts, fg::Access::StorageReadCompute);
        d.f = b.read(F, fg::Access::TexelReadCompute);
        d.b0 = b.read(b0, fg::Access::TexelReadCompute);
        d.h = b.write(h, fg::Access::StorageReadWriteCompute);  // H += F B0
      },
      [this](const First& d, fg::PassContext& pc) {
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, firstBounce_.pipeline);
        for (const Chunk& c : formFactorChunks_) {
          vk::DescriptorWrites()
              .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.starts))
              .texelBuffer(1, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, formFactorViews_[&c - formFactorChunks_.data()])
              .texelBuffer(2, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, senderSamples_ ? primarySamplesView_ : primaryView_)
              .buffer(3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.h))
              .push(ctx_, pc.cmd, firstBounce_);
          gpu::GiPush push{};
          push.counts = glm::uvec4(c.rows, c.firstRow, c.firstWord, 0);
          pushConstants(pc.cmd, firstBounce_, push);
          vkCmdDispatch(pc.cmd, groups(c.rows), 1, 1);
        }
      });
  h = pass.h;
}

}  // namespace bounce::passes

namespace bounce::passes {

TemporalGather::TemporalGather(const vk::Context& ctx, const bake::CompressedMatrix& m,
                               const bake::RowAliasTables& tables, const bake::TemporalOptions& options)
    : ctx_(ctx), options_(options) {
  bake::checkTemporalOptions(options);
  if (std::string problem = bake::checkRowAliasTables(tables, m); !problem.empty())
    throw Error("temporal GI: " + problem);
  if (m.blockData.size() != m.blockCount() * m.wordsPerBlock() || m.rowColour.size() != size_t(m.n) * 4 ||
      m.columnColour.size() != size_t(m.n) * 4)
    throw Error("temporal GI: the compressed matrix's tables are inconsistent");
  n_ = m.n;
  blockSize_ = m.blockSize;
  globalScale_ = m.globalScale;
  padded_ = std::max((n_ + 63) / 64 * 64, m.blockRows * m.blockSize);
  blockRowStart_ = storage(ctx, m.blockRowStart, "gi temporal block rows");
  blockColumn_ = storage(ctx, m.blockColumn, "gi temporal block columns");
  blockData_ = storage(ctx, m.blockData, "gi temporal blocks");
  rowColour_ = storage(ctx, m.rowColour, "gi temporal row colours");
  std::vector<float> columns(size_t(padded_) * 4, 0.0f);  // padding columns weigh 0
  std::copy(m.columnColour.begin(), m.columnColour.end(), columns.begin());
  columnColour_ = storage(ctx, columns, "gi temporal column colours");
  rowWeight_ = storage(ctx, tables.rowWeight, "gi temporal row weights");
  tables_ = storage(ctx, tables.entries, "gi temporal alias tables");
  gathered_ = zeroed(ctx, VkDeviceSize(padded_) * 16, "gi temporal y");

  // Chunks of whole block rows whose block data and alias entries each fit one binding.
  const VkDeviceSize maxRange = std::min<VkDeviceSize>(ctx.properties().limits.maxStorageBufferRange, 1ull << 31);
  const VkDeviceSize align = std::max<VkDeviceSize>(ctx.properties().limits.minStorageBufferOffsetAlignment, 8);
  const uint64_t W = m.wordsPerBlock(), B = m.blockSize;
  auto dataEnd = [&](uint32_t br) { return VkDeviceSize(m.blockRowStart[br]) * W * 4; };
  auto tableEnd = [&](uint32_t br) {  // first byte of the tables of block row br
    return br * B >= n_ ? VkDeviceSize(tables.entries.size()) * 8 : VkDeviceSize(bake::aliasTableStart(m, br * uint32_t(B))) * 8;
  };
  uint32_t br = 0;
  while (br < m.blockRows) {
    const VkDeviceSize dataStart = dataEnd(br) / align * align, tableStart = tableEnd(br) / align * align;
    uint32_t end = br + 1;
    while (end < m.blockRows && dataEnd(end + 1) - dataStart <= maxRange && tableEnd(end + 1) - tableStart <= maxRange)
      ++end;
    Chunk c;
    c.firstRow = br * m.blockSize;
    c.rows = std::min(end * m.blockSize, n_) - c.firstRow;
    c.dataOffset = dataStart;
    c.dataRange = std::max<VkDeviceSize>(dataEnd(end) - dataStart, 4);
    c.tableOffset = tableStart;
    c.tableRange = std::max<VkDeviceSize>(tableEnd(end) - tableStart, 8);
    if (c.dataRange > maxRange || c.tableRange > maxRange)
      throw Error("temporal GI: one block row of the matrix exceeds the device's binding size");
    c.firstWord = uint32_t(dataStart / 4);
    c.firstEntry = uint32_t(tableStart / 8);
    chunks_.push_back(c);
    br = end;
  }
  const VkDescriptorType S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  prep_ = vk::createComputePipeline(ctx, spv_gi_temporal_prep_comp, computeBindings({S, S, S, S, S}),
                                    sizeof(gpu::GiTemporalPush), "gi temporal prep");
  sample_ = vk::createComputePipeline(ctx, spv_gi_temporal_comp, computeBindings({S, S, S, S, S, S, S, S, S, S, S}),
                                      sizeof(gpu::GiTemporalPush), "gi temporal");
  history_ = std::make_unique<fg::HistoryStore>();
}

TemporalGather::~TemporalGather() = default;

VkDeviceSize TemporalGather::bytes() const {
  VkDeviceSize total = 0;
  for (const vk::Buffer* b : {&blockRowStart_, &blockColumn_, &blockData_, &rowColour_, &columnColour_, &rowWeight_,
                              &tables_, &gathered_})
    if (*b) total += b->size;
  // The history: two copies each of B0 (with the control) and H.
  return total + 2 * (VkDeviceSize(padded_ + 1) * 16 + VkDeviceSize(padded_) * 16);
}

VkDeviceSize TemporalGather::tableBytes() const { return tables_.size + rowWeight_.size; }

fg::BufferHandle TemporalGather::addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h) {
  const fg::HistoryBuffer state = graph.useHistory(*history_, "gi temporal primary", {VkDeviceSize(padded_ + 1) * 16});
  const fg::HistoryBuffer hist = graph.useHistory(*history_, "gi temporal irradiance", {VkDeviceSize(padded_) * 16});
  const bool valid = state.valid && hist.valid;
  const uint32_t frame = frame_++;
  auto import = [&](const char* name, const vk::Buffer& b) { return graph.importBuffer(name, b.buffer, {b.size}); };

  const fg::BufferHandle columnColour = import("gi temporal column colours", columnColour_);
  struct Prep {
    fg::BufferHandle b0, previous, current, y, columnColour;
  };
  const auto& prep = graph.addPass<Prep>(
      "gi temporal prep",
      [&](fg::PassBuilder& b, Prep& d) {
        d.b0 = b.read(b0, fg::Access::StorageReadCompute);
        d.previous = b.read(state.previous, fg::Access::StorageReadCompute);
        d.current = b.write(state.current, fg::Access::StorageWriteCompute);
        d.y = b.write(import("gi temporal y", gathered_), fg::Access::StorageWriteCompute);
        d.columnColour = b.read(columnColour, fg::Access::StorageReadCompute);
      },
      [this, valid](const Prep& d, fg::PassContext& pc) {
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, prep_.pipeline);
        vk::DescriptorWrites()
            .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.b0))
            .buffer(1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.previous))
            .buffer(2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.current))
            .buffer(3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.y))
            .buffer(4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.columnColour))
            .push(ctx_, pc.cmd, prep_);
        gpu::GiTemporalPush push{};
        push.counts = glm::uvec4(n_, padded_, valid ? 1u : 0u, 0);
        push.params = glm::vec4(options_.blend, bake::kChangeGain, 0, 0);
        vkCmdPushConstants(pc.cmd, prep_.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
        vkCmdDispatch(pc.cmd, 1, 1, 1);
      });

  struct Sample {
    fg::BufferHandle rowStart, column, data, rowColour, rowWeight, tables, y, state, previous, current, h;
  };
  const fg::BufferHandle rowStart = import("gi temporal block rows", blockRowStart_),
                         column = import("gi temporal block columns", blockColumn_),
                         data = import("gi temporal blocks", blockData_),
                         rowColour = import("gi temporal row colours", rowColour_),
                         rowWeight = import("gi temporal row weights", rowWeight_),
                         tables = import("gi temporal alias tables", tables_);
  const auto& sample = graph.addPass<Sample>(
      "gi temporal",
      [&](fg::PassBuilder& b, Sample& d) {
        const fg::Access R = fg::Access::StorageReadCompute;
        d.rowStart = b.read(rowStart, R);
        d.column = b.read(column, R);
        d.data = b.read(data, R);
        d.rowColour = b.read(rowColour, R);
        d.rowWeight = b.read(rowWeight, R);
        d.tables = b.read(tables, R);
        d.y = b.read(prep.y, R);
        d.state = b.read(prep.current, R);
        d.previous = b.read(hist.previous, R);
        d.current = b.write(hist.current, fg::Access::StorageWriteCompute);
        d.h = b.write(h, fg::Access::StorageWriteCompute);
      },
      [this, valid, frame](const Sample& d, fg::PassContext& pc) {
        vkCmdBindPipeline(pc.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, sample_.pipeline);
        for (const Chunk& c : chunks_) {
          vk::DescriptorWrites()
              .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.rowStart))
              .buffer(1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.column))
              .buffer(2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.data), c.dataOffset, c.dataRange)
              .buffer(3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.rowColour))
              .buffer(4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.rowWeight))
              .buffer(5, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.tables), c.tableOffset, c.tableRange)
              .buffer(6, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.y))
              .buffer(7, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.state))
              .buffer(8, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.previous))
              .buffer(9, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.current))
              .buffer(10, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, pc.buffer(d.h))
              .push(ctx_, pc.cmd, sample_);
          gpu::GiTemporalPush push{};
          push.counts = glm::uvec4(n_, blockSize_, c.firstRow, c.firstWord);
          push.sampling = glm::uvec4(options_.samples, options_.seed, frame, c.firstEntry);
          push.extra = glm::uvec4(padded_, valid ? 1u : 0u, 0, 0);
          push.params = glm::vec4(globalScale_, 0, 0, 0);
          vkCmdPushConstants(pc.cmd, sample_.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
          vkCmdDispatch(pc.cmd, groups(c.rows), 1, 1);
        }
      });
  return sample.h;
}

}  // namespace bounce::passes
