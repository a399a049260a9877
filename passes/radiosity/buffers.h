#pragma once
// What the radiosity GI nodes share to make and read their buffers and record their
// dispatches: uploads into device-local storage buffers, per-patch vec4 vectors, imports, the
// rows of a chunk, one dispatch. (Their pipelines' bindings come from the shaders themselves:
// vk::createComputePipeline reflects the SPIR-V.)
#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "engine/vk/binding_limits.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "shaders/shared.h"

namespace bounce::passes::gi {

// Invocations per workgroup of the one-row-per-invocation GI shaders (local_size_x).
constexpr uint32_t kGroup = 64;
inline uint32_t groups(uint32_t invocations) { return (invocations + kGroup - 1) / kGroup; }
// Patches padded to whole workgroups (B0, H and the dense rows have this many entries).
inline uint32_t paddedRows(uint32_t patches) { return (patches + kGroup - 1) / kGroup * kGroup; }
// The most vec4 a GI shader reads through a uniform buffer (64 KiB: every vector bound whole,
// since on lavapipe a uniform load at differing addresses is a gather, a storage load a loop
// over the SIMD lanes).
constexpr uint32_t kUniformVectorRows = 4096;

// A device-local storage buffer holding `bytes` of `data` (at least 16 bytes: an empty array
// still binds), with extra usage flags (texel views, uniform use).
vk::Buffer uploadBuffer(const vk::Context& ctx, const void* data, VkDeviceSize bytes, const char* name,
                        VkBufferUsageFlags extraUsage = 0);
template <class T>
vk::Buffer uploadBuffer(const vk::Context& ctx, const std::vector<T>& data, const char* name,
                        VkBufferUsageFlags extraUsage = 0) {
  return uploadBuffer(ctx, data.data(), VkDeviceSize(data.size()) * sizeof(T), name, extraUsage);
}
vk::Buffer zeroedBuffer(const vk::Context& ctx, VkDeviceSize bytes, const char* name,
                        VkBufferUsageFlags extraUsage = 0);

// A zeroed vec4-per-row buffer that shaders read as a uniform buffer (all 64 KiB bound) where
// `rows` fit kUniformVectorRows and the device allows it, else as a storage buffer (with
// `otherwise`, e.g. texel-buffer use). `uniform` says which.
vk::Buffer rowVectorBuffer(const vk::Context& ctx, uint32_t rows, bool& uniform, const char* name,
                           VkBufferUsageFlags otherwise = 0);

// A buffer imported into the graph whole, under `name`.
inline fg::BufferHandle import(fg::Graph& graph, const char* name, const vk::Buffer& b) {
  return graph.importBuffer(name, b.buffer, {b.size});
}

// The rows a chunk of units of `unitRows` rows each covers, clipped to `n` rows.
struct RowRange {
  uint32_t first = 0, count = 0;
};
inline RowRange chunkRows(const vk::UnitChunk& c, uint32_t unitRows, uint32_t n) {
  const uint32_t first = c.first * unitRows;
  return {first, std::min((c.first + c.count) * unitRows, n) - first};
}

// The chunks of a dense matrix of n rows of rowBytes each, in whole groups of kGroup rows (its
// rows are padded so, so every group starts aligned), bound as storage buffers or (texel)
// through RGBA32F texel views. Throws bounce::Error naming `what` when one group does not fit.
std::vector<vk::UnitChunk> rowGroupChunks(uint32_t n, VkDeviceSize rowBytes, const vk::BindingLimits& limits,
                                          bool texel, const std::string& what);

// The first n vec4 of a buffer, as vec3 (waits for nothing: call after the frame's fence).
std::vector<glm::vec3> readVec3(const vk::Buffer& b, uint32_t n);

// Storage buffers at bindings first, first + 1, ... (whole buffers).
vk::DescriptorWrites& storageBuffers(vk::DescriptorWrites& writes, uint32_t first,
                                     std::initializer_list<VkBuffer> buffers);

// One dispatch of a compute shader: binds the pipeline, pushes its descriptors and its push
// constants (GiPush, GiTemporalPush), dispatches groupsX workgroups.
void dispatch(const vk::Context& ctx, VkCommandBuffer cmd, const vk::Pipeline& p, vk::DescriptorWrites& writes,
              const void* push, uint32_t pushBytes, uint32_t groupsX);
template <class Push>
void dispatch(const vk::Context& ctx, VkCommandBuffer cmd, const vk::Pipeline& p, vk::DescriptorWrites& writes,
              const Push& push, uint32_t groupsX) {
  dispatch(ctx, cmd, p, writes, &push, sizeof(Push), groupsX);
}

// The summed sizes of the buffers that exist.
VkDeviceSize bytesOf(std::initializer_list<const vk::Buffer*> buffers);

}  // namespace bounce::passes::gi
