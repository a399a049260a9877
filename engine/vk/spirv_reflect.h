#pragma once
// What a shader module declares for its pipeline layout, read from the SPIR-V words: the
// descriptor bindings of set 0 with their types and array counts, the push-constant block's
// size and the workgroup size. With it a pass builds its layout from the shader itself
// (createComputePipeline(ctx, spirv, name)) instead of a binding list that must be kept in
// step with the GLSL by hand.
//
// Every resource variable of the module counts, used or not (glslang keeps declared ones), so
// the layout is a superset of what the entry point reads. Descriptor types follow from the
// declaration: a StorageBuffer block (or a Uniform BufferBlock) is a storage buffer, a Uniform
// Block a uniform buffer, samplerBuffer / imageBuffer uniform / storage texel buffers, a
// sampler2D a combined image sampler, texture2D a sampled image, image2D a storage image,
// sampler a sampler, subpassInput an input attachment. Dynamic buffers cannot be told from
// SPIR-V alone: they reflect as plain uniform or storage buffers.
#include <vulkan/vulkan.h>

#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "engine/vk/pipeline.h"

namespace bounce::vk {

struct SpirvReflection {
  VkShaderStageFlagBits stage = VK_SHADER_STAGE_COMPUTE_BIT;  // of the module's one entry point
  // Set 0 by ascending binding, each with `stage` as its stages. count: the array size
  // (1 for a single descriptor); 0 for a runtime-sized array (descriptor indexing).
  std::vector<Binding> bindings;
  uint32_t pushConstantBytes = 0;       // the block's extent (last member's offset + size); 0: none
  std::array<uint32_t, 3> localSize{};  // OpExecutionMode LocalSize (or WorkgroupSize); 0 0 0 outside compute
};

// Throws bounce::Error naming `name` (e.g. "gi gather") for words that are not SPIR-V (bad
// magic, truncated header or instruction, a reference to an undefined type), a descriptor set
// other than 0, a resource whose descriptor type cannot be told, or not exactly one entry point.
SpirvReflection reflectSpirv(std::span<const uint32_t> spirv, std::string_view name = "shader");

}  // namespace bounce::vk
