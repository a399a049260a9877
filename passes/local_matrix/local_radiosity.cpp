#include "passes/local_matrix/local_radiosity.h"

#include <chrono>
#include <string>

#include "engine/error.h"
#include "engine/vk/binding_limits.h"
#include "engine/local/far_field.h"
#include "passes/local_matrix/far_field.h"
#include "passes/radiosity/buffers.h"
#include "passes/radiosity/inject.h"
#include "passes/radiosity/spread.h"

namespace bounce::passes {

LocalRadiosity::LocalRadiosity(const vk::Context& ctx, const bake::PatchSet& ps, uint32_t renderVertexCount,
                               local::RowSource rows, const LocalGiOptions& options)
    : options_(options) {
  n_ = uint32_t(ps.size());
  if (n_ == 0) throw Error("local GI: the scene has no patches");
  if (ps.vertexWeights.size() != renderVertexCount)
    throw Error("local GI: the patches map " + std::to_string(ps.vertexWeights.size()) +
                " render vertices, the scene has " + std::to_string(renderVertexCount) + " (stale store)");
  std::vector<gpu::GiPatch> patches(n_);
  std::vector<local::PatchSite> sites(n_);
  std::vector<glm::vec3> albedo(n_);
  std::vector<float> area(n_);
  for (uint32_t i = 0; i < n_; ++i) {
    const bake::Patch& p = ps.patches[i];
    patches[i] = {glm::vec4(p.albedo, 0), glm::vec4(p.emission, 0)};
    sites[i] = {p.centre, p.area};
    albedo[i] = p.albedo;
    area[i] = p.area;
  }
  if (options.farCluster > 0)
    far_ = std::make_unique<FarFieldPass>(ctx, local::buildFarField(n_, rows, options.farCluster), area,
                                          options.farBounces);
  streamer_ = std::make_unique<local::LocalStreamer>(std::move(sites), std::move(albedo), std::move(rows),
                                                     options.streamer);
  patches_ = gi::uploadBuffer(ctx, patches, "gi patches");
  inject_ = std::make_unique<InjectPass>(ctx, ps);
  gather_ = std::make_unique<LocalGather>(ctx, n_, options.streamer.set.budget,
                                          vk::bindingLimits(ctx, options.maxBindingBytes), options.halfResolvent);
  primary_ = gi::zeroedBuffer(ctx, VkDeviceSize(gi::paddedRows(n_)) * 16, "gi primary radiosity");
  irradiance_ = gi::rowVectorBuffer(ctx, gi::paddedRows(n_), uniformH_, "gi patch irradiance");
  spread_ = std::make_unique<SpreadPass>(ctx, ps, uniformH_);
}

LocalRadiosity::~LocalRadiosity() = default;

bool LocalRadiosity::prepare(const camera::CameraPose& camera) {
  const auto start = std::chrono::steady_clock::now();
  streamer_->setViewer({camera.position, camera.forward()});
  // A finished fill is the operator in use from this frame on; then the next newer snapshot
  // starts filling (the frame waits for neither).
  bool fresh = false;
  try {
    fresh = gather_->poll();
  } catch (const std::exception& e) {  // a snapshot the GPU cannot take: keep the last good one
    if (!error_) error_ = e.what();
    filling_.reset();
  }
  if (fresh) inUse_ = std::move(filling_);
  if (gather_->canStage() && !error_)
    if (std::shared_ptr<const local::LocalSnapshot> next = streamer_->latest(gather_->version())) {
      gather_->stageAsync(next);
      filling_ = std::move(next);
    }
  lastPrepareMs_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return fresh;
}

fg::BufferHandle LocalRadiosity::addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame,
                                            const ShadowMapsOutput& shadows, fg::BufferHandle vertexIndirect) {
  const fg::BufferHandle patches = gi::import(graph, "gi patches", patches_);
  InjectPass::Targets in;
  in.b0 = gi::import(graph, "gi primary radiosity", primary_);
  const InjectPass::Targets b0 = inject_->addToGraph(graph, frame, shadows, patches, in);
  const LocalGather::Outputs local =
      gather_->addToGraph(graph, b0.b0, gi::import(graph, "gi patch irradiance", irradiance_), options_.boundary);
  fg::BufferHandle h = local.h;
  if (far_ && local.members.valid()) h = far_->addToGraph(graph, b0.b0, local.bounced, local.members, patches, h);
  return spread_->addToGraph(graph, h, vertexIndirect);
}

VkDeviceSize LocalRadiosity::bytes() const {
  return gi::bytesOf({&patches_, &primary_, &irradiance_}) + inject_->bytes() + gather_->bytes() + spread_->bytes() +
         (far_ ? far_->bytes() : 0);
}

std::vector<glm::vec3> LocalRadiosity::readPrimary() const { return gi::readVec3(primary_, n_); }
std::vector<glm::vec3> LocalRadiosity::readIrradiance() const { return gi::readVec3(irradiance_, n_); }

}  // namespace bounce::passes
