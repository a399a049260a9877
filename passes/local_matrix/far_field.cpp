#include "passes/local_matrix/far_field.h"

#include <bit>
#include <string>

#include "engine/error.h"
#include "gi_local_far_clusters_comp.spv.h"
#include "gi_local_far_irradiance_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

FarFieldPass::FarFieldPass(const vk::Context& ctx, const local::FarField& far, const std::vector<float>& area,
                           uint32_t bounces)
    : ctx_(ctx), bounces_(bounces) {
  if (bounces == 0 || bounces > 16) throw Error("far field: " + std::to_string(bounces) + " bounces (use 1..16)");
  patches_ = uint32_t(far.rowStart.size() - 1);
  clusters_ = far.clusters;
  clusterSize_ = far.clusterSize;
  if (area.size() != patches_ || far.cluster.size() != far.value.size() || far.rowStart.back() != far.cluster.size())
    throw Error("far field: " + std::to_string(area.size()) + " areas and an inconsistent far row table for " +
                std::to_string(patches_) + " patches");
  std::vector<uint32_t> rows(2 * far.cluster.size());
  for (size_t k = 0; k < far.cluster.size(); ++k) {
    if (far.cluster[k] >= clusters_) throw Error("far field: a row names cluster " + std::to_string(far.cluster[k]));
    rows[2 * k] = far.cluster[k];
    rows[2 * k + 1] = std::bit_cast<uint32_t>(far.value[k]);
  }
  area_ = gi::uploadBuffer(ctx, area, "gi local far areas");
  rowStart_ = gi::uploadBuffer(ctx, far.rowStart, "gi local far rows");
  rows_ = gi::uploadBuffer(ctx, rows, "gi local far row entries");
  clusterRadiosity_ = gi::zeroedBuffer(ctx, VkDeviceSize(clusters_) * 16, "gi local far clusters");
  clustersPipe_ = vk::createComputePipeline(ctx, spv_gi_local_far_clusters_comp, "gi local far clusters");
  irradiancePipe_ = vk::createComputePipeline(ctx, spv_gi_local_far_irradiance_comp, "gi local far irradiance");
}

VkDeviceSize FarFieldPass::bytes() const { return gi::bytesOf({&area_, &rowStart_, &rows_, &clusterRadiosity_}); }

fg::BufferHandle FarFieldPass::addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle bounced,
                                          fg::BufferHandle members, fg::BufferHandle patches, fg::BufferHandle h) {
  const fg::Access R = fg::Access::StorageReadCompute, RW = fg::Access::StorageReadWriteCompute;
  const fg::BufferHandle area = gi::import(graph, "gi local far areas", area_),
                         clusters = gi::import(graph, "gi local far clusters", clusterRadiosity_),
                         rowStart = gi::import(graph, "gi local far rows", rowStart_),
                         rows = gi::import(graph, "gi local far row entries", rows_);
  fg::BufferHandle radiosity = clusters;
  for (uint32_t k = 0; k < bounces_; ++k) {
    struct Clusters {
      fg::BufferHandle area, b0, bounced, out;
    };
    const auto& c = graph.addPass<Clusters>(
        "gi local far clusters",
        [&](fg::PassBuilder& b, Clusters& d) {
          d.area = b.read(area, R);
          d.b0 = b.read(b0, R);
          d.bounced = b.read(bounced, R);
          d.out = b.write(radiosity, fg::Access::StorageWriteCompute);
        },
        [this](const Clusters& d, fg::PassContext& pc) {
          vk::DescriptorWrites w;
          gi::storageBuffers(w, 0, {pc.buffer(d.area), pc.buffer(d.b0), pc.buffer(d.bounced), pc.buffer(d.out)});
          gpu::GiPush push{};
          push.counts = glm::uvec4(clusters_, clusterSize_, patches_, 0);
          gi::dispatch(ctx_, pc.cmd, clustersPipe_, w, push, gi::groups(clusters_));
        });
    struct Irradiance {
      fg::BufferHandle members, rowStart, rows, clusters, h, patches, bounced;
    };
    const auto& irr = graph.addPass<Irradiance>(
        "gi local far irradiance",
        [&](fg::PassBuilder& b, Irradiance& d) {
          d.members = b.read(members, R);
          d.rowStart = b.read(rowStart, R);
          d.rows = b.read(rows, R);
          d.clusters = b.read(c.out, R);
          d.h = b.write(h, RW);  // members keep theirs
          d.patches = b.read(patches, R);
          d.bounced = b.write(c.bounced, RW);  // outside patches get rho H
        },
        [this](const Irradiance& d, fg::PassContext& pc) {
          vk::DescriptorWrites w;
          gi::storageBuffers(w, 0, {pc.buffer(d.members), pc.buffer(d.rowStart), pc.buffer(d.rows),
                                    pc.buffer(d.clusters), pc.buffer(d.h), pc.buffer(d.patches),
                                    pc.buffer(d.bounced)});
          gpu::GiPush push{};
          push.counts = glm::uvec4(patches_, 0, 0, 0);
          gi::dispatch(ctx_, pc.cmd, irradiancePipe_, w, push, gi::groups(patches_));
        });
    radiosity = c.out;
    h = irr.h;
    bounced = irr.bounced;
  }
  return h;
}

}  // namespace bounce::passes
