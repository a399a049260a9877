#pragma once
// The local matrix on the GPU (docs/radiosity.md, "The local matrix"): the nodes that light a
// scene far larger than one matrix from the operator a local::LocalStreamer publishes.
//   gi local stream      a transfer node: on a frame after a new snapshot, copies its slots,
//                        rows and resolvent from host-visible staging into the GPU buffers
//   gi local emission    per slot: the boundary term g from the member's row outside the set
//                        (the outside patches' B0 plus their bounced light b) and e = B0 + rho g
//   gi local gather      per slot: B = R e, a dense row of the resolvent per channel (fp32), or
//                        B = e + (R - I) e with R - I in halves scaled per row
//   gi local irradiance  per member: H = g + F_LL B at its scene patch, and b = B - B0
// B0 and H are per patch of the whole scene (gi inject writes B0 for every patch; gi spread
// reads H); a patch outside the set keeps the H and b it had when it last was a member. The
// CPU reference is local::LocalMatrix::irradiance().
#include <cstdint>
#include <future>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "engine/local/local_streamer.h"
#include "engine/vk/binding_limits.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"

namespace bounce::passes {

class LocalGather {
 public:
  // scenePatches: the patches of B0 and H; capacity: the local set's slots. halfResolvent: R - I
  // in half precision with a scale per row (half the bytes of fp32; error below 1e-3 of H).
  LocalGather(const vk::Context& ctx, uint32_t scenePatches, uint32_t capacity, const vk::BindingLimits& limits,
              bool halfResolvent = false);
  ~LocalGather();

  // Starts writing `snapshot` into the staging buffers on a thread of its own (call between
  // frames, after the previous frame's fence, and only when canStage()); poll() on a later
  // frame says when it is there, and the next addToGraph() copies it to the GPU in
  // gi local stream. The frame thread never waits for the copy into staging (200 MB of R at
  // 4096 slots). Throws bounce::Error for a snapshot of another capacity; poll() rethrows what
  // the fill met (patches beyond the scene), and the operator in use stays.
  void stageAsync(std::shared_ptr<const local::LocalSnapshot> snapshot);
  bool canStage() const { return !filling_.valid() && !pendingCopy_; }
  // True once, on the first call after a started fill is done: a new operator to stream.
  bool poll();
  // stageAsync and wait (tests).
  void stage(const local::LocalSnapshot& snapshot);
  bool hasOperator() const { return hasOperator_; }  // a snapshot was staged
  uint64_t version() const { return version_; }       // of the last snapshot staged

  struct Outputs {
    fg::BufferHandle h;        // the version written (the input's without an operator yet)
    fg::BufferHandle bounced;  // b per scene patch, this frame's for members (none without an operator)
    fg::BufferHandle members;  // uint per scene patch: 1 in the set (none without an operator)
  };
  // b0: vec4 per scene patch (gi inject's); h: vec4 per scene patch, read and written.
  // boundary = false leaves the outside black.
  Outputs addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h, bool boundary = true);

  VkDeviceSize bytes() const;  // the GPU buffers (not the staging)
  std::vector<glm::vec3> readBounced() const;  // b per scene patch (after a frame's fence)

 private:
  struct Staged;  // a device buffer and its host-visible staging twin
  void checkShape(const local::LocalSnapshot& snapshot) const;
  void fillStaging(const local::LocalSnapshot& snapshot);
  Staged& staged(int which);
  void ensureEntries(int which, VkDeviceSize bytes);

  const vk::Context& ctx_;
  uint32_t scenePatches_ = 0, capacity_ = 0, padded_ = 0;
  bool half_ = false;
  uint64_t version_ = 0;
  bool hasOperator_ = false, pendingCopy_ = false;
  std::vector<vk::UnitChunk> rowChunks_;  // of R: whole groups of 64 rows per storage binding
  std::vector<std::unique_ptr<Staged>> staged_;
  std::future<uint64_t> filling_;  // the fill of the staging, returning its snapshot's version
  vk::Buffer bounced_, e_, g_, b_;
  vk::Pipeline emission_, gather_, irradiance_;
};

}  // namespace bounce::passes
