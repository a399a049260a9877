#pragma once
// The block-compressed matrix on the GPU, as gi gather and gi temporal read it: the block rows
// and block columns (u32), the blocks in the GPU layout (bake::gpuBlockWords; shared.h), the
// row colour factors (vec4 per patch) and the column colour factors, zero padded to `rows`
// (whole blocks: the padding columns weigh 0).
#include <string>

#include "engine/bake/block_format.h"
#include "engine/vk/resources.h"

namespace bounce::passes {

struct GpuBlockMatrix {
  // Buffers named "<prefix> block rows", "<prefix> blocks", ...; dataUsage is added to the
  // blocks' storage usage (the gather reads them through texel views). Throws bounce::Error
  // naming `what` for an inconsistent matrix.
  GpuBlockMatrix(const vk::Context& ctx, const bake::CompressedMatrix& m, uint32_t rows, VkBufferUsageFlags dataUsage,
                 const std::string& prefix, const std::string& what);

  vk::Buffer rowStart, column, data, rowColour, columnColour;
  VkDeviceSize bytes() const;
};

}  // namespace bounce::passes
