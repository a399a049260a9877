#pragma once
// The frame graph: passes declare what they read and write (setup, run at once), the graph
// compiles the declarations into a plain-data plan (cull, order, lifetimes, usage, aliasing,
// barriers) and then records the surviving passes (execute, run later) with barriers, debug
// labels and timestamps. A Graph is rebuilt every frame; ResourcePool and HistoryStore
// persist across frames. Design after skaarj1989/FrameGraph and google/filament's FrameGraph
// (versioned handles, culling by reference from sinks), vuk (one access table, merged reads)
// and Granite's render graph (history resources).
//
//   fg::Graph graph;
//   auto& gather = graph.addPass<GatherData>("gather",
//       [&](fg::PassBuilder& b, GatherData& d) {
//         d.in = b.read(radiosity, fg::Access::StorageReadCompute);
//         d.out = b.write(b.create("gathered", fg::BufferDesc{bytes}),
//                         fg::Access::StorageWriteCompute);
//       },
//       [=](const GatherData& d, fg::PassContext& ctx) { ... ctx.buffer(d.out) ... });
//   fg::CompiledGraph plan = graph.compile();
//   graph.execute(plan, cmd, pool, &timer, &labels);
#include <vulkan/vulkan.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "framegraph/access.h"

namespace bounce::fg {

// A mistake in the graph's declarations; the message names the pass and the resource.
class GraphError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BufferDesc {
  VkDeviceSize size = 0;
  bool operator==(const BufferDesc&) const = default;
};

struct ImageDesc {
  VkFormat format = VK_FORMAT_UNDEFINED;
  VkExtent2D extent{};
  uint32_t layers = 1;  // 6 with cube = true for a cube map
  uint32_t mips = 1;
  bool cube = false;
  bool operator==(const ImageDesc& o) const {
    return format == o.format && extent.width == o.extent.width &&
           extent.height == o.extent.height && layers == o.layers && mips == o.mips &&
           cube == o.cube;
  }
};

inline constexpr uint32_t kNone = ~0u;

// A version of a resource in one graph. Each write returns the next version; reads may
// name any existing version, writes only the latest.
struct BufferHandle {
  uint32_t id = kNone;
  uint32_t version = 0;
  uint32_t graph = 0;  // which Graph made it
  bool valid() const { return id != kNone; }
};
struct ImageHandle {
  uint32_t id = kNone;
  uint32_t version = 0;
  uint32_t graph = 0;
  bool valid() const { return id != kNone; }
};

class Graph;
class HistoryStore;
class ResourcePool;
class GpuTimer;
struct CompiledGraph;
struct BoundResource;  // execute-time binding of a resource to its physical objects

// Given to a pass's setup. Every call checks its handle at once and throws GraphError
// naming the pass and the resource: handle of another graph or out of range, write of a
// stale version, read of a transient no pass wrote, access kind that does not fit the
// resource, the same resource used twice by one pass.
class PassBuilder {
 public:
  BufferHandle create(std::string_view name, const BufferDesc& desc);
  ImageHandle create(std::string_view name, const ImageDesc& desc);
  BufferHandle read(BufferHandle h, Access a);
  ImageHandle read(ImageHandle h, Access a);
  BufferHandle write(BufferHandle h, Access a);  // returns the new version
  ImageHandle write(ImageHandle h, Access a);
  void sideEffect();  // the pass is never culled

 private:
  friend class Graph;
  PassBuilder(Graph& g, uint32_t pass) : graph_(g), pass_(pass) {}
  Graph& graph_;
  uint32_t pass_;
};

// Given to a pass's execute: the command buffer and the physical objects behind the
// handles the pass declared (using an undeclared handle throws GraphError).
class PassContext {
 public:
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  uint64_t frame = 0;  // frames executed with this pool so far

  VkBuffer buffer(BufferHandle h) const;
  VkImage image(ImageHandle h) const;
  VkImageView view(ImageHandle h) const;                  // whole image (2D, array or cube)
  VkImageView view(ImageHandle h, uint32_t layer) const;  // one layer as 2D (transients)
  const BufferDesc& desc(BufferHandle h) const;
  const ImageDesc& desc(ImageHandle h) const;

 private:
  friend class Graph;
  uint32_t check(uint32_t id, uint32_t graphId, bool image) const;
  const Graph* graph_ = nullptr;
  uint32_t pass_ = 0;
  const std::vector<BoundResource>* bound_ = nullptr;
};

// Previous-frame resources: two physical copies per name, owned by the pool, swapped at the
// end of each frame whose graph wrote `current`. `previous` is read-only and counts as
// written; `valid` is false while it holds no earlier frame's contents (first frame, or
// after the description changed) and the pass must then not use its contents.
struct HistoryBuffer {
  BufferHandle previous, current;
  bool valid = false;
};
struct HistoryImage {
  ImageHandle previous, current;
  bool valid = false;
};

class HistoryStore {
 public:
  HistoryStore();
  // Frames whose contents `name` holds (0: none yet); for tests and tools.
  uint64_t framesWritten(std::string_view name) const;
  uint32_t currentSlot(std::string_view name) const;  // physical copy written this frame

  struct Entry {
    std::string name;
    bool isImage = false;
    BufferDesc buffer;
    ImageDesc image;
    uint32_t current = 0;  // slot written this frame; 1 - current holds the previous frame
    uint64_t frames = 0;
    uint32_t usage = 0;  // usage flags fixed by the first frame (growing later is an error)
    VkImageLayout layout[2] = {VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_UNDEFINED};
  };
  const uint64_t id;  // distinguishes stores inside a pool
  std::vector<Entry> entries;
  // Called by Graph::execute after recording; public so that tests can step frames.
  void endFrame(const CompiledGraph& plan);

  Entry* find(std::string_view name);
  const Entry* find(std::string_view name) const;
};

// ---- The compiled plan: plain data, no GPU objects ----

enum class Origin : uint8_t { Transient, Imported, History };

struct Barrier {
  uint32_t resource = kNone;  // logical resource (CompiledGraph::resources)
  uint32_t physical = kNone;  // CompiledGraph::physicals
  VkPipelineStageFlags2 srcStage = 0, dstStage = 0;
  VkAccessFlags2 srcAccess = 0, dstAccess = 0;
  VkImageLayout oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;  // images only
  VkImageLayout newLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  bool operator==(const Barrier&) const = default;
};

struct CompiledPass {
  uint32_t pass = kNone;  // declaration index
  std::string name;
  std::vector<Barrier> barriers;  // recorded before the pass
};

struct CompiledResource {
  std::string name;
  bool isImage = false;
  Origin origin = Origin::Transient;
  uint32_t physical = kNone;  // kNone: used by no surviving pass, never created
  uint32_t firstUse = kNone;  // positions in CompiledGraph::passes
  uint32_t lastUse = kNone;
  uint32_t usage = 0;  // VkBufferUsageFlags or VkImageUsageFlags from its accesses
};

struct Physical {
  bool isImage = false;
  Origin origin = Origin::Transient;
  BufferDesc buffer;
  ImageDesc image;
  uint32_t usage = 0;                  // union over the logical resources on it
  std::vector<uint32_t> resources;     // logical resources, in order of use
  uint32_t historyEntry = kNone, historySlot = kNone;  // Origin::History
  VkImageLayout endLayout = VK_IMAGE_LAYOUT_UNDEFINED;  // layout after the frame
};

struct CompiledGraph {
  uint32_t graph = 0;
  std::vector<CompiledPass> passes;  // surviving passes in execution order
  std::vector<bool> culled;          // per declared pass
  std::vector<CompiledResource> resources;
  std::vector<Physical> physicals;
  std::vector<Barrier> finalBarriers;  // imports with a final access
  uint64_t historyStore = 0;             // HistoryStore::id of the graph's store, 0: none
  std::vector<uint32_t> writtenHistory;  // its entries whose current was written

  std::vector<std::string> passNames() const;
  const CompiledPass* findPass(std::string_view name) const;
  uint32_t findResource(std::string_view name) const;  // kNone if absent
};

// Debug-utils label entry points (vkGetDeviceProcAddr with VK_EXT_debug_utils enabled);
// null pointers record no labels.
struct DebugLabels {
  PFN_vkCmdBeginDebugUtilsLabelEXT begin = nullptr;
  PFN_vkCmdEndDebugUtilsLabelEXT end = nullptr;
};

class Graph {
 public:
  Graph();
  ~Graph();
  Graph(const Graph&) = delete;
  Graph& operator=(const Graph&) = delete;

  // Setup runs now; execute runs in Graph::execute if the pass survives culling.
  // Data is explicit: graph.addPass<MyData>(name, setup, execute).
  template <class Data, class Setup, class Execute>
  const Data& addPass(std::string name, Setup&& setup, Execute&& execute) {
    auto data = std::make_shared<Data>();
    uint32_t pass = beginPass(std::move(name));
    PassBuilder builder(*this, pass);
    setup(builder, *data);
    setExecute(pass, [data, exec = std::forward<Execute>(execute)](PassContext& ctx) {
      exec(static_cast<const Data&>(*data), ctx);
    });
    return *data;
  }
  void addPass(std::string name, const std::function<void(PassBuilder&)>& setup,
               std::function<void(PassContext&)> execute);

  // External resources. `initial` is the last access before this graph; `final`, if set,
  // is the state the graph leaves the resource in (e.g. Present, SampledFragment,
  // HostRead). Writing an import is a side effect.
  BufferHandle importBuffer(std::string_view name, VkBuffer buffer, const BufferDesc& desc,
                            Access initial = Access::None,
                            std::optional<Access> final = std::nullopt);
  ImageHandle importImage(std::string_view name, VkImage image, VkImageView view,
                          const ImageDesc& desc, Access initial = Access::None,
                          std::optional<Access> final = std::nullopt);

  HistoryBuffer useHistory(HistoryStore& store, std::string_view name, const BufferDesc& desc);
  HistoryImage useHistory(HistoryStore& store, std::string_view name, const ImageDesc& desc);

  // Pure: no GPU work. Throws GraphError (e.g. a dependency cycle, naming pass and resource).
  CompiledGraph compile() const;

  // Records the plan's passes into cmd. Creates/reuses physical resources in the pool,
  // swaps the history store this graph used. The timer's results are read after the
  // frame's fence (GpuTimer::results). pipelineBarrier2: vkCmdPipelineBarrier2KHR on a
  // Vulkan 1.2 device; null uses the Vulkan 1.3 core entry point.
  void execute(const CompiledGraph& plan, VkCommandBuffer cmd, ResourcePool& pool,
               GpuTimer* timer = nullptr, const DebugLabels* labels = nullptr,
               PFN_vkCmdPipelineBarrier2 pipelineBarrier2 = nullptr);

  // Graphviz DOT: passes (culled ones dashed grey), resource versions, read/write edges.
  std::string graphviz(const CompiledGraph& plan) const;

  uint32_t id() const { return id_; }

  // ---- Declarations, readable by the compile phases and tests ----
  struct Use {
    uint32_t resource;
    uint32_t version;  // version read, or version overwritten by a write
    Access access;
  };
  struct Pass {
    std::string name;
    std::vector<Use> uses;
    bool sideEffect = false;
    std::function<void(PassContext&)> execute;
  };
  struct Resource {
    std::string name;
    bool isImage = false;
    Origin origin = Origin::Transient;
    BufferDesc buffer;
    ImageDesc image;
    std::vector<uint32_t> producers;  // per version: writing pass, kNone for version 0
    VkBuffer externalBuffer = VK_NULL_HANDLE;
    VkImage externalImage = VK_NULL_HANDLE;
    VkImageView externalView = VK_NULL_HANDLE;
    Access initial = Access::None;
    std::optional<Access> final;
    HistoryStore* store = nullptr;  // Origin::History
    uint32_t historyEntry = kNone, historySlot = kNone;
    bool historyPrevious = false;  // read-only side of a history pair
  };
  const std::vector<Pass>& passes() const { return passes_; }
  const std::vector<Resource>& resources() const { return resources_; }

 private:
  friend class PassBuilder;
  friend class PassContext;
  uint32_t beginPass(std::string name);
  void setExecute(uint32_t pass, std::function<void(PassContext&)> fn);
  uint32_t addResource(Resource r);
  std::pair<uint32_t, uint32_t> addHistory(HistoryStore& store, std::string_view name,
                                           bool isImage, const BufferDesc& bd,
                                           const ImageDesc& id);
  uint32_t use(uint32_t pass, uint32_t id, uint32_t version, uint32_t graphId, Access a,
               bool write, bool image);
  std::string describe(uint32_t resource) const;

  uint32_t id_;
  std::vector<Pass> passes_;
  std::vector<Resource> resources_;
  std::vector<HistoryStore*> stores_;
};

}  // namespace bounce::fg
