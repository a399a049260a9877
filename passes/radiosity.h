#pragma once
// The radiosity GI nodes (issue 3; ../shared/design/methods.md sections 1 and 5):
//   gi inject  - primary radiosity per patch B0 from the frame's lights, sampled through the
//                shadow maps at the bake's sample points, plus emission (for the compressed
//                matrix also x = B0 times its column colour factors, what the gather reads)
//   gi gather  - incident indirect irradiance per patch H = T B0: one product with the
//                multi-bounce matrix T (block-compressed or dense fp32), whatever the bounces
//     or gi bounce 1..K - the classic iterative gather (K products with F, dense or over its
//                non-zeros), the baseline
//     or gi temporal prep + gi temporal - temporal radiosity (issue 5, TemporalGather below):
//                Q alias-table samples per patch per frame, carried across frames
//   gi first bounce - where the compressed matrix leaves the first bounce out (its blocks
//                encode T - F): H += F B0 from F's non-zeros, after the gather or temporal
//   gi spread  - H to the render vertices (up to 4 patches each), the buffer forward reads
//     or gi radiosity + gi vertex gather - where the bake has a vertex gather: B = B0 + rho H
//                per patch, then each vertex's own sparse row over B (form_factors.h)
// The renderer adds them only when the lights changed (or when asked), so a static scene
// runs no GI dispatch after its first frame. Every resource is created from a bake::Bake at
// construction; bytes() is what they hold on the GPU.
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/bake.h"
#include "engine/bake/temporal.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/shadow_maps.h"
#include "shaders/shared.h"

namespace bounce::passes {

enum class GiMethod { MultiBounce, Iterative, Temporal };

struct RadiosityOptions {
  GiMethod method = GiMethod::MultiBounce;
  int iterativeBounces = 3;         // GiMethod::Iterative: K products with F per frame (1..16)
  // GiMethod::Iterative over F's non-zeros alone (CSR, gi_bounce_sparse.comp) instead of the
  // dense F: the stronger classic baseline where F is sparse (R rays per patch: at most R
  // non-zeros per row).
  bool iterativeSparse = false;
  bake::TemporalOptions temporal;  // GiMethod::Temporal: samples Q, blend w, seed
  // Largest matrix binding in bytes (0: the device's limits); the gathers cut larger matrices
  // into chunks of whole rows. Tests set it small to run the chunked path on small scenes.
  uint64_t maxBindingBytes = 0;
};

// What `--gi auto` (the walkthrough's default) runs for a bake: of the two ways to light its
// K bounces alike (up to the matrix's compression), the one that reads fewer bytes per frame.
// The multi-bounce gather reads the matrix once (and F's non-zeros once where it leaves them
// the first bounce); the classic gather over F's non-zeros reads
// F (8 bytes a non-zero) K times, and wins where F is sparse and K small (ray-cast form
// factors in an occluded scene: Sponza at K = 3). Infinite bounces: always the gather.
struct GiChoice {
  GiMethod method = GiMethod::MultiBounce;
  bool iterativeSparse = false;
  int iterativeBounces = 0;                  // the bake's K, where the classic gather is chosen
  uint64_t gatherBytes = 0, sparseBytes = 0;  // per frame: the matrix, K x F's non-zeros
};
GiChoice chooseGi(const bake::Bake& bake);

// Temporal radiosity as its own frame-graph node pair (engine/bake/temporal.h has the method
// and its CPU reference): "gi temporal prep" (the change of B0, this frame's blend a and
// y = B0 - (1 - a) B0_prev) and "gi temporal" (Q samples per patch of the compressed matrix
// through the alias tables; H = (1 - a) H_prev + est(T y)). B0 and H of the last temporal
// frame are history resources of the graph (fg::HistoryStore, kept by this object; their
// two copies live in the pool the graph executes with). Cost per frame O(N Q).
class TemporalGather {
 public:
  // Uploads the matrix and the tables. Throws bounce::Error for bad options or tables that do
  // not belong to the matrix.
  TemporalGather(const vk::Context& ctx, const bake::CompressedMatrix& m, const bake::RowAliasTables& tables,
                 const bake::TemporalOptions& options);
  ~TemporalGather();

  // b0: vec4 per patch, paddedCount() entries (the padding zero); h: where H goes (vec4 per
  // patch, at least patchCount()). Returns the version of h written. Each call is one frame
  // of the random streams (frame() counts them).
  fg::BufferHandle addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h);

  uint32_t patchCount() const { return n_; }
  uint32_t paddedCount() const { return padded_; }
  uint32_t frame() const { return frame_; }
  const bake::TemporalOptions& options() const { return options_; }
  uint32_t settleFrames() const { return bake::settleFrames(options_); }
  VkDeviceSize bytes() const;       // its buffers, the history copies included
  VkDeviceSize tableBytes() const;  // the alias tables and row weights alone

 private:
  struct Chunk {
    uint32_t firstRow = 0, rows = 0;
    VkDeviceSize dataOffset = 0, dataRange = 0, tableOffset = 0, tableRange = 0;
    uint32_t firstWord = 0, firstEntry = 0;
  };
  const vk::Context& ctx_;
  bake::TemporalOptions options_;
  uint32_t n_ = 0, padded_ = 0, blockSize_ = 0, frame_ = 0;
  float globalScale_ = 1;
  vk::Pipeline prep_, sample_;
  vk::Buffer blockRowStart_, blockColumn_, blockData_, rowColour_, columnColour_, rowWeight_, tables_, gathered_;
  std::vector<Chunk> chunks_;
  std::unique_ptr<fg::HistoryStore> history_;
};

class RadiosityPasses {
 public:
  // Throws bounce::Error if the bake lacks what the method needs (a matrix, form factors) or
  // its sizes disagree with the render scene's vertex count.
  RadiosityPasses(const vk::Context& ctx, const bake::Bake& bake, uint32_t renderVertexCount,
                  const RadiosityOptions& options = {});
  ~RadiosityPasses();

  // Adds inject -> gather (or bounces) -> spread; returns the version of `vertexIndirect`
  // the spread wrote (forward reads that one). `frame` is copied into the pass's uniforms.
  fg::BufferHandle addToGraph(fg::Graph& graph, const gpu::FrameUniforms& frame, const ShadowMapsOutput& shadows,
                              fg::BufferHandle vertexIndirect);

  uint32_t patchCount() const { return n_; }
  VkDeviceSize bytes() const;  // GPU memory of the GI resources (matrix, patch data, buffers)
  // Frames the passes must run after the lights last changed: 1, or for the temporal method
  // until its estimate has settled (bake::settleFrames).
  uint32_t settleFrames() const;
  TemporalGather* temporal() { return temporal_.get(); }  // GiMethod::Temporal, else null
  const TemporalGather* temporal() const { return temporal_.get(); }
  // Of the last GI frame (waits for nothing: call after the frame's fence).
  std::vector<glm::vec3> readPrimary() const;     // B0 per patch
  // B0 per sample point (patch-major) where the first bounce gathers sender samples, else empty
  std::vector<glm::vec3> readPrimarySamples() const;
  std::vector<glm::vec3> readIrradiance() const;  // H per patch

 private:
  struct Chunk {
    uint32_t firstRow = 0, rows = 0;
    VkDeviceSize offset = 0, range = 0;  // bytes of the matrix binding
    uint32_t firstWord = 0;              // compressed: uvec4 offset of the binding
  };
  std::vector<Chunk> rowChunks(uint32_t rowBytes) const;  // dense matrices (rows of rowBytes)
  // Sparse rows (rowStart: rows + 1 entry offsets) in chunks of whole rows whose entries of
  // entryBytes each fit one texel buffer view (offsets aligned down; firstWord: the first
  // entry a view holds). `what` names the matrix in errors.
  std::vector<Chunk> sparseRowChunks(const std::vector<uint64_t>& rowStart, VkDeviceSize entryBytes,
                                     const char* what) const;
  // x: B0 (dense) or B0 * column colours (compressed, written by gi inject).
  void addGather(fg::Graph& graph, fg::BufferHandle x, fg::BufferHandle& h);
  void addBounces(fg::Graph& graph, fg::BufferHandle patches, fg::BufferHandle& b0, fg::BufferHandle& h);
  // H += F B0 where the compressed matrix leaves the first bounce out.
  void addFirstBounce(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle& h);
  void uploadFormFactors(const vk::Context& ctx, const bake::SparseMatrix& F);
  fg::BufferHandle addVertexGather(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h, fg::BufferHandle patches,
                                   fg::BufferHandle vertexIndirect);

  const vk::Context& ctx_;
  RadiosityOptions options_;
  uint32_t n_ = 0, padded_ = 0, vertices_ = 0, samplesPerPatch_ = 0;
  VkDeviceSize maxRange_ = 0;
  bool compressed_ = false;
  bool uniformX_ = false;
  bool uniformH_ = false;  // the spread reads H from a uniform buffer (gi_spread.comp)  // the compressed gather reads x from a uniform buffer (gi_gather.comp)
  uint32_t blockSize_ = 0;
  float globalScale_ = 1;
  vk::Pipeline inject_, gather_, gatherDense_, bounce_, bounceSparse_, firstBounce_, spread_;
  vk::Buffer uniforms_, patches_, samples_, weights_, primary_, irradiance_, ping_[2];
  vk::Buffer blockRowStart_, blockColumn_, blockData_, rowColour_, columnColour_;  // compressed matrix
  vk::Buffer scaled_;  // per frame: B0 * column colours (gi inject writes it)
  vk::Buffer dense_[3];                                  // dense matrix, or F (iterative) in [0]
  // F's non-zeros (iterativeSparse, or a matrix that leaves the first bounce out): row starts,
  // entries (column, value bits: RG32UI) and a view of the entries per chunk of whole rows.
  vk::Buffer formFactorRows_, formFactorEntries_;
  std::vector<Chunk> formFactorChunks_;
  std::vector<VkBufferView> formFactorViews_;
  bool firstBounceSeparate_ = false;
  // The first bounce over sender samples (bake.senderFormFactors): each sample's B0, written by
  // gi inject and read by gi first bounce through primarySamplesView_.
  bool senderSamples_ = false;
  vk::Buffer primarySamples_;
  VkBufferView primarySamplesView_ = VK_NULL_HANDLE;
  std::vector<Chunk> chunks_;
  VkSampler shadowSampler_ = VK_NULL_HANDLE;
  std::unique_ptr<TemporalGather> temporal_;
  // Vertex gather (bake.vertexGather): rows (uint per vertex + 1), entries (patch | count << 22),
  // B = B0 + rho H (uniform buffer where it fits).
  vk::Buffer vertexGatherStart_, vertexGatherEntries_, radiosity_;
  std::vector<Chunk> vertexChunks_;  // rows per view of the entries (firstWord: first entry)
  // Texel buffer views: the gather reads entries and B through them (on lavapipe a texel fetch
  // at differing addresses is a vectorised gather, a storage-buffer load a loop over lanes).
  std::vector<VkBufferView> bufferViews_, entryViews_;
  // The compressed gather's block data or the iterative gather's F, one view per chunk; the
  // iterative gather's B0 and ping buffers.
  std::vector<VkBufferView> dataViews_;
  VkBufferView primaryView_ = VK_NULL_HANDLE, pingViews_[2] = {};
  VkBufferView radiosityView_ = VK_NULL_HANDLE;
  VkBufferView scaledView_ = VK_NULL_HANDLE;  // the wide gather's x (over scaled_)
  // A view kept in bufferViews_ (destroyed with this object).
  VkBufferView texelView(const vk::Context& ctx, VkBuffer buffer, VkFormat format, VkDeviceSize offset,
                         VkDeviceSize range);
  // One such view of b per chunk (its offset and range, clipped to b's end).
  std::vector<VkBufferView> chunkViews(const vk::Context& ctx, const std::vector<Chunk>& chunks, const vk::Buffer& b,
                                       VkFormat format);
  vk::Pipeline radiosityPipe_, vertexGather_;
  float vertexGatherScale_ = 0;
};

}  // namespace bounce::passes
