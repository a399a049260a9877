#include "passes/radiosity/radiosity.h"

#include <string>

#include "engine/error.h"
#include "engine/vk/binding_limits.h"
#include "passes/radiosity/buffers.h"
#include "passes/radiosity/first_bounce.h"
#include "passes/radiosity/inject.h"
#include "passes/radiosity/iterative_bounces.h"
#include "passes/radiosity/matrix_gather.h"
#include "passes/radiosity/spread.h"
#include "passes/radiosity/vertex_gather.h"

namespace bounce::passes {
namespace {

std::unique_ptr<TemporalGather> makeTemporal(const vk::Context& ctx, const bake::Bake& bake,
                                             const RadiosityOptions& options) {
  if (bake.params.compression == bake::Compression::None)
    throw Error("radiosity: temporal GI samples the compressed matrix; this bake's matrix is uncompressed "
                "(bake with compression block16 or block8)");
  const bake::CompressedMatrix& m = bake.matrix;
  if (m.n != bake.patches.size()) throw Error("radiosity: the bake's compressed matrix does not match its patches");
  if (!bake.aliasTables.empty())
    return std::make_unique<TemporalGather>(ctx, m, bake.aliasTables, options.temporal, options.maxBindingBytes);
  // A bake made without tables (e.g. by hand): build them now.
  return std::make_unique<TemporalGather>(ctx, m, bake::buildRowAliasTables(m), options.temporal,
                                          options.maxBindingBytes);
}

}  // namespace

RadiosityPasses::RadiosityPasses(const vk::Context& ctx, const bake::Bake& bake, uint32_t renderVertexCount,
                                 const RadiosityOptions& options) {
  const bake::PatchSet& ps = bake.patches;
  n_ = uint32_t(ps.size());
  if (n_ == 0) throw Error("radiosity: the bake has no patches");
  if (ps.vertexWeights.size() != renderVertexCount)
    throw Error("radiosity: the bake maps " + std::to_string(ps.vertexWeights.size()) +
                " render vertices, the scene has " + std::to_string(renderVertexCount) + " (stale bake)");
  const vk::BindingLimits limits = vk::bindingLimits(ctx, options.maxBindingBytes);
  std::vector<gpu::GiPatch> patches(n_);
  for (uint32_t i = 0; i < n_; ++i)
    patches[i] = {glm::vec4(ps.patches[i].albedo, 0), glm::vec4(ps.patches[i].emission, 0)};
  patches_ = gi::uploadBuffer(ctx, patches, "gi patches");
  inject_ = std::make_unique<InjectPass>(ctx, ps);

  // The operator; B0 has as many rows as it reads (whole blocks of a compressed matrix).
  uint32_t rowsForB0 = gi::paddedRows(n_);
  if (options.method == GiMethod::Temporal) {
    temporal_ = makeTemporal(ctx, bake, options);
    rowsForB0 = temporal_->paddedCount();
  } else if (options.method == GiMethod::MultiBounce) {
    gather_ = std::make_unique<MatrixGather>(ctx, bake, limits);
    rowsForB0 = gather_->inputRows();
  }
  primary_ = gi::zeroedBuffer(ctx, VkDeviceSize(rowsForB0) * 16, "gi primary radiosity",
                              VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  if (options.method == GiMethod::Iterative)
    bounces_ = std::make_unique<IterativeBounces>(ctx, bake.formFactors, n_, options.iterativeBounces,
                                                  options.iterativeSparse, primary_, limits);
  // A compressed matrix without its first bounce (its blocks encode T - F): gi first bounce adds
  // F B0 after the gather or the temporal estimate.
  if (options.method != GiMethod::Iterative && bake.params.compression != bake::Compression::None &&
      bake.matrix.firstBounceSeparate)
    firstBounce_ = std::make_unique<FirstBounce>(ctx, bake, primary_, limits);

  // H: the spread reads it from a uniform buffer (all 64 KiB of the shader's array) where it fits.
  irradiance_ = gi::rowVectorBuffer(ctx, gi::paddedRows(n_), uniformH_, "gi patch irradiance");
  if (bake.vertexGather.rows != 0)
    vertexGather_ = std::make_unique<VertexGather>(ctx, bake, limits);
  else
    spread_ = std::make_unique<SpreadPass>(ctx, ps, uniformH_);
}

RadiosityPasses::~RadiosityPasses() = default;

fg::BufferHandle RadiosityPasses::addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame,
                                             const ShadowMapsOutput& shadows, fg::BufferHandle vertexIndirect) {
  const fg::BufferHandle patches = gi::import(graph, "gi patches", patches_);
  fg::BufferHandle h = gi::import(graph, "gi patch irradiance", irradiance_);
  InjectPass::Targets in;
  in.b0 = gi::import(graph, "gi primary radiosity", primary_);
  if (gather_ && gather_->compressed()) {
    in.columnColours = gather_->importColumnColours(graph);
    in.x = gather_->importInput(graph);
  }
  if (firstBounce_ && firstBounce_->senderSamples()) in.sampleB0 = firstBounce_->importSampleB0(graph);
  const InjectPass::Targets b0 = inject_->addToGraph(graph, frame, shadows, patches, in);

  if (temporal_)
    h = temporal_->addToGraph(graph, b0.b0, h);
  else if (gather_)
    h = gather_->addToGraph(graph, gather_->compressed() ? b0.x : b0.b0, h);
  else
    h = bounces_->addToGraph(graph, patches, b0.b0, h);
  if (firstBounce_) h = firstBounce_->addToGraph(graph, firstBounce_->senderSamples() ? b0.sampleB0 : b0.b0, h);

  if (vertexGather_) return vertexGather_->addToGraph(graph, b0.b0, h, patches, vertexIndirect);
  return spread_->addToGraph(graph, h, vertexIndirect);
}

VkDeviceSize RadiosityPasses::bytes() const {
  VkDeviceSize total = gi::bytesOf({&patches_, &primary_, &irradiance_}) + inject_->bytes();
  if (gather_) total += gather_->bytes();
  if (bounces_) total += bounces_->bytes();
  if (temporal_) total += temporal_->bytes();
  if (firstBounce_) total += firstBounce_->bytes();
  if (spread_) total += spread_->bytes();
  if (vertexGather_) total += vertexGather_->bytes();
  return total;
}

uint32_t RadiosityPasses::settleFrames() const { return temporal_ ? temporal_->settleFrames() : 1; }

std::vector<glm::vec3> RadiosityPasses::readPrimary() const { return gi::readVec3(primary_, n_); }

std::vector<glm::vec3> RadiosityPasses::readPrimarySamples() const {
  return firstBounce_ ? firstBounce_->readSampleB0() : std::vector<glm::vec3>{};
}

std::vector<glm::vec3> RadiosityPasses::readIrradiance() const { return gi::readVec3(irradiance_, n_); }

}  // namespace bounce::passes
