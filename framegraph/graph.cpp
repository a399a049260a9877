// Declaration side of the graph: passes, resources, versioned handles, history pairs.
// Every declaration is checked where it is made, so errors name the pass that made them.
#include "framegraph/graph.h"

#include <atomic>

namespace bounce::fg {
namespace {

uint32_t nextGraphId() {
  static std::atomic<uint32_t> next{1};
  return next++;
}

uint64_t nextStoreId() {
  static std::atomic<uint64_t> next{1};
  return next++;
}

}  // namespace

Graph::Graph() : id_(nextGraphId()) {}
Graph::~Graph() = default;

uint32_t Graph::beginPass(std::string name) {
  passes_.push_back(Pass{std::move(name), {}, false, {}});
  return uint32_t(passes_.size() - 1);
}

void Graph::setExecute(uint32_t pass, std::function<void(PassContext&)> fn) {
  passes_[pass].execute = std::move(fn);
}

void Graph::addPass(std::string name, const std::function<void(PassBuilder&)>& setup,
                    std::function<void(PassContext&)> execute) {
  uint32_t pass = beginPass(std::move(name));
  PassBuilder builder(*this, pass);
  setup(builder);
  setExecute(pass, std::move(execute));
}

uint32_t Graph::addResource(Resource r) {
  if (r.final == Access::None)
    throw GraphError("frame graph: import '" + r.name + "' has final access None; leave it unset");
  r.producers.assign(1, kNone);
  resources_.push_back(std::move(r));
  return uint32_t(resources_.size() - 1);
}

std::string Graph::describe(uint32_t resource) const {
  return "resource '" + resources_[resource].name + "'";
}

uint32_t Graph::use(uint32_t pass, uint32_t id, uint32_t version, uint32_t graphId, Access a,
                    bool write, bool image) {
  const std::string where = "frame graph: pass '" + passes_[pass].name + "' ";
  const char* kind = image ? "image" : "buffer";
  if (graphId != id_ || id >= resources_.size())
    throw GraphError(where + "uses an " + (id == kNone ? "empty " : "") + kind +
                     " handle (#" + std::to_string(id) + ") that is not from this graph");
  Resource& r = resources_[id];
  const std::string what = describe(id);
  if (r.isImage != image) throw GraphError(where + "uses " + what + " with a wrong handle type");
  if (version >= r.producers.size())
    throw GraphError(where + "uses version " + std::to_string(version) + " of " + what +
                     ", which does not exist");
  const AccessInfo& info = accessInfo(a);
  if (info.finalOnly)
    throw GraphError(where + "uses " + what + " with " + info.name +
                     ", which is only an import's initial or final access");
  if (info.write != write)
    throw GraphError(where + (write ? "writes " : "reads ") + what + " with " + info.name +
                     ", a " + (info.write ? "write" : "read") + " access");
  if ((image ? info.imageUsage : info.bufferUsage) == 0)
    throw GraphError(where + "uses " + what + " with " + info.name + ", not valid for a " +
                     kind);
  for (const Use& u : passes_[pass].uses)
    if (u.resource == id)
      throw GraphError(where + "uses " + what +
                       " twice; declare one access (e.g. StorageReadWriteCompute)");
  if (!write) {
    bool defined = r.producers[version] != kNone || r.origin == Origin::Imported ||
                   r.historyPrevious;
    if (!defined)
      throw GraphError(where + "reads " + what + ", which no pass wrote before");
  } else {
    if (r.historyPrevious)
      throw GraphError(where + "writes " + what + ", the read-only previous frame of a history");
    uint32_t latest = uint32_t(r.producers.size() - 1);
    if (version != latest)
      throw GraphError(where + "writes stale version " + std::to_string(version) + " of " +
                       what + " (latest is version " + std::to_string(latest) +
                       "); use the handle the last write returned");
  }
  passes_[pass].uses.push_back(Use{id, version, a});
  if (!write) return version;
  r.producers.push_back(pass);
  return version + 1;
}

BufferHandle PassBuilder::create(std::string_view name, const BufferDesc& desc) {
  if (desc.size == 0)
    throw GraphError("frame graph: pass '" + graph_.passes_[pass_].name + "' creates buffer '" +
                     std::string(name) + "' of size 0");
  Graph::Resource r;
  r.name = name;
  r.buffer = desc;
  return {graph_.addResource(std::move(r)), 0, graph_.id_};
}

ImageHandle PassBuilder::create(std::string_view name, const ImageDesc& desc) {
  if (desc.extent.width == 0 || desc.extent.height == 0 || desc.layers == 0 || desc.mips == 0 ||
      desc.format == VK_FORMAT_UNDEFINED || (desc.cube && desc.layers % 6 != 0))
    throw GraphError("frame graph: pass '" + graph_.passes_[pass_].name + "' creates image '" +
                     std::string(name) + "' with an invalid description");
  Graph::Resource r;
  r.name = name;
  r.isImage = true;
  r.image = desc;
  return {graph_.addResource(std::move(r)), 0, graph_.id_};
}

BufferHandle PassBuilder::read(BufferHandle h, Access a) {
  return {h.id, graph_.use(pass_, h.id, h.version, h.graph, a, false, false), h.graph};
}
ImageHandle PassBuilder::read(ImageHandle h, Access a) {
  return {h.id, graph_.use(pass_, h.id, h.version, h.graph, a, false, true), h.graph};
}
BufferHandle PassBuilder::write(BufferHandle h, Access a) {
  return {h.id, graph_.use(pass_, h.id, h.version, h.graph, a, true, false), h.graph};
}
ImageHandle PassBuilder::write(ImageHandle h, Access a) {
  return {h.id, graph_.use(pass_, h.id, h.version, h.graph, a, true, true), h.graph};
}
void PassBuilder::sideEffect() { graph_.passes_[pass_].sideEffect = true; }

BufferHandle Graph::importBuffer(std::string_view name, VkBuffer buffer, const BufferDesc& desc,
                                 Access initial, std::optional<Access> final) {
  Resource r;
  r.name = name;
  r.origin = Origin::Imported;
  r.buffer = desc;
  r.externalBuffer = buffer;
  r.initial = initial;
  r.final = final;
  return {addResource(std::move(r)), 0, id_};
}

ImageHandle Graph::importImage(std::string_view name, VkImage image, VkImageView view,
                               const ImageDesc& desc, Access initial,
                               std::optional<Access> final) {
  Resource r;
  r.name = name;
  r.origin = Origin::Imported;
  r.isImage = true;
  r.image = desc;
  r.externalImage = image;
  r.externalView = view;
  r.initial = initial;
  r.final = final;
  return {addResource(std::move(r)), 0, id_};
}

namespace {

// Finds or (re)creates the store entry; a changed description restarts the history.
HistoryStore::Entry& historyEntry(HistoryStore& store, std::string_view name, bool isImage,
                                  const BufferDesc& buffer, const ImageDesc& image) {
  HistoryStore::Entry* e = store.find(name);
  if (!e) {
    store.entries.push_back({});
    e = &store.entries.back();
    e->name = name;
  }
  if (e->isImage != isImage || !(e->buffer == buffer) || !(e->image == image)) {
    std::string keep = e->name;
    *e = HistoryStore::Entry{};
    e->name = keep;
    e->isImage = isImage;
    e->buffer = buffer;
    e->image = image;
  }
  return *e;
}

}  // namespace

std::pair<uint32_t, uint32_t> Graph::addHistory(HistoryStore& store, std::string_view name,
                                              bool isImage, const BufferDesc& bd,
                                              const ImageDesc& id) {
  const std::string base(name);
  if (!stores_.empty() && stores_[0] != &store)
    throw GraphError("frame graph: history '" + base +
                     "' uses a second HistoryStore; one graph uses one store");
  if (stores_.empty()) stores_.push_back(&store);
  for (const Resource& r : resources_)
    if (r.origin == Origin::History && r.name == base + ".current")
      throw GraphError("frame graph: history '" + base + "' is used twice in one graph");
  HistoryStore::Entry& e = historyEntry(store, name, isImage, bd, id);
  Resource r;
  r.isImage = isImage;
  r.origin = Origin::History;
  r.buffer = bd;
  r.image = id;
  r.store = &store;
  r.historyEntry = uint32_t(&e - store.entries.data());
  Resource prev = r;
  prev.name = base + ".previous";
  prev.historySlot = 1 - e.current;
  prev.historyPrevious = true;
  r.name = base + ".current";
  r.historySlot = e.current;
  uint32_t p = addResource(std::move(prev));
  return {p, addResource(std::move(r))};
}

HistoryBuffer Graph::useHistory(HistoryStore& store, std::string_view name,
                                const BufferDesc& desc) {
  auto [p, c] = addHistory(store, name, false, desc, {});
  return {{p, 0, id_}, {c, 0, id_}, store.framesWritten(name) > 0};
}

HistoryImage Graph::useHistory(HistoryStore& store, std::string_view name,
                               const ImageDesc& desc) {
  auto [p, c] = addHistory(store, name, true, {}, desc);
  return {{p, 0, id_}, {c, 0, id_}, store.framesWritten(name) > 0};
}

// ---- HistoryStore ----

HistoryStore::HistoryStore() : id(nextStoreId()) {}

HistoryStore::Entry* HistoryStore::find(std::string_view name) {
  for (Entry& e : entries)
    if (e.name == name) return &e;
  return nullptr;
}
const HistoryStore::Entry* HistoryStore::find(std::string_view name) const {
  for (const Entry& e : entries)
    if (e.name == name) return &e;
  return nullptr;
}

uint64_t HistoryStore::framesWritten(std::string_view name) const {
  const Entry* e = find(name);
  return e ? e->frames : 0;
}

uint32_t HistoryStore::currentSlot(std::string_view name) const {
  const Entry* e = find(name);
  return e ? e->current : 0;
}

void HistoryStore::endFrame(const CompiledGraph& plan) {
  if (plan.historyStore != id) return;
  for (const Physical& p : plan.physicals)
    if (p.origin == Origin::History) {
      Entry& e = entries[p.historyEntry];
      e.layout[p.historySlot] = p.endLayout;
      e.usage = p.usage;
    }
  for (uint32_t entry : plan.writtenHistory) {
    entries[entry].frames++;
    entries[entry].current = 1 - entries[entry].current;
  }
}

// ---- CompiledGraph queries ----

std::vector<std::string> CompiledGraph::passNames() const {
  std::vector<std::string> names;
  for (const CompiledPass& p : passes) names.push_back(p.name);
  return names;
}

const CompiledPass* CompiledGraph::findPass(std::string_view name) const {
  for (const CompiledPass& p : passes)
    if (p.name == name) return &p;
  return nullptr;
}

uint32_t CompiledGraph::findResource(std::string_view name) const {
  for (uint32_t i = 0; i < resources.size(); ++i)
    if (resources[i].name == name) return i;
  return kNone;
}

}  // namespace bounce::fg
