// Graph compilation as named phases over plain data: cull, order, lifetimes, usage,
// aliasing, barriers. No GPU objects are touched, so tests compare the plan directly.
#include <algorithm>
#include <cassert>
#include <functional>
#include <queue>

#include "framegraph/graph.h"

namespace bounce::fg {
namespace {

using Pass = Graph::Pass;
using Resource = Graph::Resource;
using Use = Graph::Use;

bool isWrite(const Use& u) { return accessInfo(u.access).write; }

// Phase 1, cull: a pass survives if a sink needs it. Sinks are side-effect passes and
// writers of imported or history resources; a pass needs the producer of every version it
// reads and, for writes that keep contents, of the version it overwrites.
std::vector<bool> cull(const std::vector<Pass>& passes, const std::vector<Resource>& resources) {
  std::vector<bool> alive(passes.size(), false);
  std::vector<uint32_t> work;
  for (uint32_t p = 0; p < passes.size(); ++p) {
    bool sink = passes[p].sideEffect;
    for (const Use& u : passes[p].uses)
      sink |= isWrite(u) && resources[u.resource].origin != Origin::Transient;
    if (sink) {
      alive[p] = true;
      work.push_back(p);
    }
  }
  while (!work.empty()) {
    uint32_t p = work.back();
    work.pop_back();
    for (const Use& u : passes[p].uses) {
      if (isWrite(u) && !accessInfo(u.access).readsPrevious) continue;
      uint32_t producer = resources[u.resource].producers[u.version];
      if (producer != kNone && !alive[producer]) {
        alive[producer] = true;
        work.push_back(producer);
      }
    }
  }
  return alive;
}

struct Edge {
  uint32_t from, to, resource;
};

// Ordering constraints between surviving passes, per resource: the producer of a version
// runs before its readers (RAW), and every access of a version runs before the next
// surviving writer of a later version (WAR, WAW). Reading an older version after a newer
// one was declared is therefore allowed, and can form cycles.
std::vector<Edge> orderingEdges(const std::vector<Pass>& passes,
                                const std::vector<Resource>& resources,
                                const std::vector<bool>& alive) {
  std::vector<Edge> edges;
  for (uint32_t p = 0; p < passes.size(); ++p) {
    if (!alive[p]) continue;
    for (const Use& u : passes[p].uses) {
      const Resource& r = resources[u.resource];
      uint32_t producer = r.producers[u.version];
      if (producer != kNone && alive[producer]) edges.push_back({producer, p, u.resource});
      // This use touches version u.version (reads it, or overwrites it to make +1).
      for (uint32_t v = u.version + 1 + (isWrite(u) ? 1 : 0); v < r.producers.size(); ++v)
        if (alive[r.producers[v]]) {
          edges.push_back({p, r.producers[v], u.resource});
          break;
        }
    }
  }
  return edges;
}

[[noreturn]] void throwCycle(const std::vector<Pass>& passes,
                             const std::vector<Resource>& resources,
                             const std::vector<Edge>& edges, const std::vector<int>& indegree) {
  // Walk backwards along edges between unscheduled passes until a pass repeats.
  uint32_t start = kNone;
  for (uint32_t p = 0; p < indegree.size(); ++p)
    if (indegree[p] > 0) start = p;
  std::vector<const Edge*> path;
  std::vector<int> seenAt(passes.size(), -1);
  uint32_t at = start;
  while (seenAt[at] < 0) {
    seenAt[at] = int(path.size());
    for (const Edge& e : edges)
      if (e.to == at && indegree[e.from] > 0) {
        path.push_back(&e);
        at = e.from;
        break;
      }
  }
  std::string msg = "frame graph: dependency cycle:";
  for (size_t i = path.size(); i-- > size_t(seenAt[at]);)
    msg += " pass '" + passes[path[i]->from].name + "' before pass '" + passes[path[i]->to].name +
           "' (resource '" + resources[path[i]->resource].name + "');";
  msg.pop_back();
  throw GraphError(msg);
}

// Phase 2, order: topological order of the surviving passes; among ready passes the
// earliest declared runs first, so a graph without reordering constraints keeps its order.
std::vector<uint32_t> order(const std::vector<Pass>& passes,
                            const std::vector<Resource>& resources,
                            const std::vector<bool>& alive) {
  std::vector<Edge> edges = orderingEdges(passes, resources, alive);
  std::vector<int> indegree(passes.size(), 0);
  for (const Edge& e : edges) indegree[e.to]++;
  std::priority_queue<uint32_t, std::vector<uint32_t>, std::greater<>> ready;
  for (uint32_t p = 0; p < passes.size(); ++p)
    if (alive[p] && indegree[p] == 0) ready.push(p);
  std::vector<uint32_t> result;
  while (!ready.empty()) {
    uint32_t p = ready.top();
    ready.pop();
    result.push_back(p);
    for (const Edge& e : edges)
      if (e.from == p && --indegree[e.to] == 0) ready.push(e.to);
  }
  if (result.size() != size_t(std::count(alive.begin(), alive.end(), true)))
    throwCycle(passes, resources, edges, indegree);
  return result;
}

// One access of a physical resource, in execution order.
struct Step {
  uint32_t position;  // in plan.passes
  uint32_t resource;
  Access access;
};

struct SyncState {
  VkPipelineStageFlags2 stages;
  VkAccessFlags2 access;  // writes still to be made available (0 after reads)
  VkImageLayout layout;
  bool read;              // the last access was a read group ...
  VkAccessFlags2 readAccess;  // ... covering these accesses
};

SyncState initialState(const Resource& r) {
  SyncState s{VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, VK_ACCESS_2_MEMORY_WRITE_BIT,
              VK_IMAGE_LAYOUT_UNDEFINED, false, 0};
  if (r.origin == Origin::Imported && r.initial != Access::None) {
    const AccessInfo& a = accessInfo(r.initial);
    s = {a.stage, a.write ? a.access : 0, a.layout, !a.write, a.write ? 0 : a.access};
  } else if (r.origin == Origin::History && r.historyPrevious) {
    const HistoryStore::Entry& e = r.store->entries[r.historyEntry];
    if (e.frames > 0) s.layout = e.layout[r.historySlot];
  }
  if (!r.isImage) s.layout = VK_IMAGE_LAYOUT_UNDEFINED;
  return s;
}

// Phase 6, barriers for one physical resource: consecutive reads in one layout form a
// group with a single barrier before the group's first pass (its destination covers all
// of them); each write is its own group. A group after a read group waits for all those
// reads. A new logical resource on an aliased physical starts from UNDEFINED.
void barriersFor(CompiledGraph& plan, uint32_t physical, const std::vector<Step>& steps,
                 SyncState state, const std::vector<Resource>& resources) {
  Physical& phys = plan.physicals[physical];
  auto emit = [&](std::vector<Barrier>& list, uint32_t resource, VkPipelineStageFlags2 stages,
                  VkAccessFlags2 access, VkImageLayout layout, bool write, bool discard) {
    bool covered = state.read && !write && layout == state.layout && !discard &&
                   (stages & ~state.stages) == 0 && (access & ~state.readAccess) == 0;
    if (!covered)
      list.push_back({resource, physical, state.stages, stages, state.access, access,
                      discard ? VK_IMAGE_LAYOUT_UNDEFINED : state.layout, layout});
    state = {stages, write ? access : 0, layout, !write, write ? 0 : access};
  };
  uint32_t previousResource = steps.empty() ? kNone : steps[0].resource;
  for (size_t i = 0; i < steps.size();) {
    const AccessInfo& first = accessInfo(steps[i].access);
    VkImageLayout layout = phys.isImage ? first.layout : VK_IMAGE_LAYOUT_UNDEFINED;
    VkPipelineStageFlags2 stages = first.stage;
    VkAccessFlags2 access = first.access;
    size_t end = i + 1;
    if (!first.write)
      for (; end < steps.size(); ++end) {
        const AccessInfo& next = accessInfo(steps[end].access);
        if (next.write || steps[end].resource != steps[i].resource ||
            (phys.isImage && next.layout != layout))
          break;
        stages |= next.stage;
        access |= next.access;
      }
    bool discard = phys.isImage && steps[i].resource != previousResource;
    previousResource = steps[i].resource;
    emit(plan.passes[steps[i].position].barriers, steps[i].resource, stages, access, layout,
         first.write, discard);
    i = end;
  }
  // Imports with a requested final access end in it.
  if (phys.origin == Origin::Imported) {
    const Resource& r = resources[phys.resources[0]];
    if (r.final) {
      const AccessInfo& f = accessInfo(*r.final);
      VkImageLayout layout = phys.isImage ? f.layout : VK_IMAGE_LAYOUT_UNDEFINED;
      emit(plan.finalBarriers, phys.resources[0], f.stage, f.access, layout, false, false);
    }
  }
  phys.endLayout = phys.isImage ? state.layout : VK_IMAGE_LAYOUT_UNDEFINED;
}

}  // namespace

CompiledGraph Graph::compile() const {
  CompiledGraph plan;
  plan.graph = id_;
  if (!stores_.empty()) plan.historyStore = stores_[0]->id;

  std::vector<bool> alive = cull(passes_, resources_);
  plan.culled.resize(passes_.size());
  for (size_t p = 0; p < passes_.size(); ++p) plan.culled[p] = !alive[p];

  for (uint32_t p : order(passes_, resources_, alive))
    plan.passes.push_back({p, passes_[p].name, {}});

  // Phases 3 and 4, lifetimes and usage flags: first/last position of each resource and
  // the union of the usage flags of its accesses by surviving passes.
  plan.resources.resize(resources_.size());
  for (uint32_t i = 0; i < resources_.size(); ++i) {
    const Resource& r = resources_[i];
    plan.resources[i].name = r.name;
    plan.resources[i].isImage = r.isImage;
    plan.resources[i].origin = r.origin;
  }
  for (uint32_t pos = 0; pos < plan.passes.size(); ++pos)
    for (const Use& u : passes_[plan.passes[pos].pass].uses) {
      CompiledResource& cr = plan.resources[u.resource];
      if (cr.firstUse == kNone) cr.firstUse = pos;
      cr.lastUse = pos;
      const AccessInfo& a = accessInfo(u.access);
      cr.usage |= cr.isImage ? a.imageUsage : a.bufferUsage;
    }

  // Phase 5, aliasing: imports and history each get their own physical resource; a
  // transient reuses the physical of an earlier transient with an equal description whose
  // last use came before its first use (greedy interval reuse, usage flags united).
  std::vector<uint32_t> byFirstUse;
  for (uint32_t i = 0; i < resources_.size(); ++i) {
    const Resource& r = resources_[i];
    bool used = plan.resources[i].firstUse != kNone;
    if (used || (r.origin == Origin::Imported && r.final)) byFirstUse.push_back(i);
  }
  std::stable_sort(byFirstUse.begin(), byFirstUse.end(), [&](uint32_t a, uint32_t b) {
    return plan.resources[a].firstUse < plan.resources[b].firstUse;
  });
  std::vector<uint32_t> physicalLastUse;
  for (uint32_t i : byFirstUse) {
    const Resource& r = resources_[i];
    CompiledResource& cr = plan.resources[i];
    uint32_t chosen = kNone;
    if (r.origin == Origin::Transient)
      for (uint32_t p = 0; p < plan.physicals.size() && chosen == kNone; ++p) {
        const Physical& ph = plan.physicals[p];
        if (ph.origin == Origin::Transient && ph.isImage == r.isImage &&
            ph.buffer == r.buffer && ph.image == r.image && physicalLastUse[p] < cr.firstUse)
          chosen = p;
      }
    if (chosen == kNone) {
      Physical ph;
      ph.isImage = r.isImage;
      ph.origin = r.origin;
      ph.buffer = r.buffer;
      ph.image = r.image;
      ph.historyEntry = r.historyEntry;
      ph.historySlot = r.historySlot;
      plan.physicals.push_back(ph);
      physicalLastUse.push_back(0);
      chosen = uint32_t(plan.physicals.size() - 1);
    }
    Physical& ph = plan.physicals[chosen];
    ph.resources.push_back(i);
    ph.usage |= cr.usage;
    physicalLastUse[chosen] = cr.lastUse;
    cr.physical = chosen;
  }

  // History copies swap roles every frame, so both carry the usage of both roles, and
  // that usage is fixed once created (a copy cannot gain usage and keep its contents).
  for (uint32_t i = 0; i < resources_.size(); ++i) {
    const Resource& r = resources_[i];
    if (r.origin != Origin::History || r.historyPrevious) continue;
    uint32_t usage = plan.resources[i].usage | plan.resources[i - 1].usage;  // pair: i-1, i
    const HistoryStore::Entry& e = r.store->entries[r.historyEntry];
    if (e.frames > 0 && (usage & ~e.usage) != 0)
      throw GraphError("frame graph: history '" + e.name +
                       "' is used in a way (usage flags) its first frame did not declare");
    if (e.usage != 0) usage |= e.usage;
    for (uint32_t j : {i - 1, i})
      if (plan.resources[j].physical != kNone) plan.physicals[plan.resources[j].physical].usage = usage;
    bool written = false;
    for (const CompiledPass& cp : plan.passes)
      for (const Use& u : passes_[cp.pass].uses) written |= u.resource == i && isWrite(u);
    if (written) plan.writtenHistory.push_back(r.historyEntry);
  }

  // Phase 6, barriers, per physical resource over its accesses in execution order.
  std::vector<std::vector<Step>> steps(plan.physicals.size());
  for (uint32_t pos = 0; pos < plan.passes.size(); ++pos)
    for (const Use& u : passes_[plan.passes[pos].pass].uses)
      steps[plan.resources[u.resource].physical].push_back({pos, u.resource, u.access});
  for (uint32_t p = 0; p < plan.physicals.size(); ++p)
    barriersFor(plan, p, steps[p], initialState(resources_[plan.physicals[p].resources[0]]),
                resources_);
  return plan;
}

}  // namespace bounce::fg
