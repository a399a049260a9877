// Recording a compiled plan: bind physical objects, then per pass a debug label, a
// timestamp pair, one vkCmdPipelineBarrier2 with the plan's barriers, and the pass itself.
#include <cassert>

#include "framegraph/graph.h"
#include "framegraph/pool.h"
#include "framegraph/timer.h"

namespace bounce::fg {

struct BoundResource {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkImage image = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  const std::vector<VkImageView>* layerViews = nullptr;
};

namespace {

void recordBarriers(VkCommandBuffer cmd, const std::vector<Barrier>& barriers,
                    const CompiledGraph& plan, const std::vector<BoundResource>& bound,
                    PFN_vkCmdPipelineBarrier2 pipelineBarrier2) {
  if (barriers.empty()) return;
  std::vector<VkBufferMemoryBarrier2> buffers;
  std::vector<VkImageMemoryBarrier2> images;
  for (const Barrier& b : barriers) {
    const Physical& ph = plan.physicals[b.physical];
    const BoundResource& br = bound[b.resource];
    if (ph.isImage) {
      VkImageMemoryBarrier2 ib{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
      ib.srcStageMask = b.srcStage;
      ib.srcAccessMask = b.srcAccess;
      ib.dstStageMask = b.dstStage;
      ib.dstAccessMask = b.dstAccess;
      ib.oldLayout = b.oldLayout;
      ib.newLayout = b.newLayout;
      ib.srcQueueFamilyIndex = ib.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
      ib.image = br.image;
      ib.subresourceRange = {aspectOfFormat(ph.image.format), 0, VK_REMAINING_MIP_LEVELS, 0,
                             VK_REMAINING_ARRAY_LAYERS};
      images.push_back(ib);
    } else {
      VkBufferMemoryBarrier2 bb{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER_2};
      bb.srcStageMask = b.srcStage;
      bb.srcAccessMask = b.srcAccess;
      bb.dstStageMask = b.dstStage;
      bb.dstAccessMask = b.dstAccess;
      bb.srcQueueFamilyIndex = bb.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
      bb.buffer = br.buffer;
      bb.offset = 0;
      bb.size = VK_WHOLE_SIZE;
      buffers.push_back(bb);
    }
  }
  VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dep.bufferMemoryBarrierCount = uint32_t(buffers.size());
  dep.pBufferMemoryBarriers = buffers.data();
  dep.imageMemoryBarrierCount = uint32_t(images.size());
  dep.pImageMemoryBarriers = images.data();
  pipelineBarrier2(cmd, &dep);
}

}  // namespace

void Graph::execute(const CompiledGraph& plan, VkCommandBuffer cmd, ResourcePool& pool,
                    GpuTimer* timer, const DebugLabels* labels,
                    PFN_vkCmdPipelineBarrier2 pipelineBarrier2) {
  if (!pipelineBarrier2) pipelineBarrier2 = vkCmdPipelineBarrier2;
  if (plan.graph != id_) throw GraphError("frame graph: execute() got a plan of another graph");
  pool.beginFrame();

  // Physical objects: pooled transients and history copies, or the imported handles.
  std::vector<BoundResource> physical(plan.physicals.size());
  for (uint32_t p = 0; p < plan.physicals.size(); ++p) {
    const Physical& ph = plan.physicals[p];
    const Resource& r = resources_[ph.resources[0]];
    BoundResource& b = physical[p];
    if (ph.origin == Origin::Imported) {
      b = {r.externalBuffer, r.externalImage, r.externalView, nullptr};
    } else if (ph.isImage) {
      const PooledImage& img =
          ph.origin == Origin::History
              ? pool.history(r.store->id, ph.historyEntry, ph.historySlot, ph.image, ph.usage)
              : pool.acquire(ph.image, ph.usage);
      b = {VK_NULL_HANDLE, img.image, img.view, &img.layerViews};
    } else {
      const PooledBuffer& buf =
          ph.origin == Origin::History
              ? pool.history(r.store->id, ph.historyEntry, ph.historySlot, ph.buffer, ph.usage)
              : pool.acquire(ph.buffer, ph.usage);
      b = {buf.buffer, VK_NULL_HANDLE, VK_NULL_HANDLE, nullptr};
    }
  }
  std::vector<BoundResource> bound(resources_.size());
  for (uint32_t i = 0; i < resources_.size(); ++i)
    if (plan.resources[i].physical != kNone) bound[i] = physical[plan.resources[i].physical];

  if (timer) timer->reset(cmd);
  for (const CompiledPass& cp : plan.passes) {
    if (labels && labels->begin) {
      VkDebugUtilsLabelEXT label{VK_STRUCTURE_TYPE_DEBUG_UTILS_LABEL_EXT};
      label.pLabelName = cp.name.c_str();
      labels->begin(cmd, &label);
    }
    if (timer) timer->begin(cmd, cp.name);
    recordBarriers(cmd, cp.barriers, plan, bound, pipelineBarrier2);
    PassContext ctx;
    ctx.cmd = cmd;
    ctx.frame = pool.frame();
    ctx.graph_ = this;
    ctx.pass_ = cp.pass;
    ctx.bound_ = &bound;
    if (passes_[cp.pass].execute) passes_[cp.pass].execute(ctx);
    if (timer) timer->end(cmd);
    if (labels && labels->end) labels->end(cmd);
  }
  recordBarriers(cmd, plan.finalBarriers, plan, bound, pipelineBarrier2);
  for (HistoryStore* store : stores_) store->endFrame(plan);
}

// ---- PassContext ----

uint32_t PassContext::check(uint32_t id, uint32_t graphId, bool image) const {
  const Graph::Pass& pass = graph_->passes_[pass_];
  if (graphId == graph_->id_ && id < graph_->resources_.size() &&
      graph_->resources_[id].isImage == image)
    for (const Graph::Use& u : pass.uses)
      if (u.resource == id) return id;
  throw GraphError("frame graph: pass '" + pass.name + "' uses a" +
                   (image ? "n image" : " buffer") + " handle" +
                   (id < graph_->resources_.size() && graphId == graph_->id_
                        ? " ('" + graph_->resources_[id].name + "')"
                        : std::string()) +
                   " it did not declare in setup");
}

VkBuffer PassContext::buffer(BufferHandle h) const {
  return (*bound_)[check(h.id, h.graph, false)].buffer;
}
VkImage PassContext::image(ImageHandle h) const {
  return (*bound_)[check(h.id, h.graph, true)].image;
}
VkImageView PassContext::view(ImageHandle h) const {
  return (*bound_)[check(h.id, h.graph, true)].view;
}
VkImageView PassContext::view(ImageHandle h, uint32_t layer) const {
  const BoundResource& b = (*bound_)[check(h.id, h.graph, true)];
  if (b.layerViews && layer < b.layerViews->size()) return (*b.layerViews)[layer];
  if (layer == 0 && graph_->resources_[h.id].image.layers == 1) return b.view;
  throw GraphError("frame graph: pass '" + graph_->passes_[pass_].name + "' asks for layer " +
                   std::to_string(layer) + " of image '" + graph_->resources_[h.id].name +
                   "', which has no such layer view");
}
const BufferDesc& PassContext::desc(BufferHandle h) const {
  return graph_->resources_[check(h.id, h.graph, false)].buffer;
}
const ImageDesc& PassContext::desc(ImageHandle h) const {
  return graph_->resources_[check(h.id, h.graph, true)].image;
}

}  // namespace bounce::fg
