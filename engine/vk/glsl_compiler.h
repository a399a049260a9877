#pragma once
// Runtime GLSL -> SPIR-V through the glslang C++ API, for shaders whose text is only known at
// run time (the OpenColorIO display function, engine/colour/display_transform.h). Shaders
// known at build time go through shaders/ (glslangValidator) instead.
//
// Target: Vulkan 1.2, SPIR-V 1.5, GLSL "#version 450" unless the source says otherwise,
// glslang's default resource limits. Thread-safe: glslang is initialised once per process.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bounce::vk {

// Compiles one shader stage with entry point main. Throws bounce::Error naming
// nameForErrors and carrying glslang's log ("ERROR: <name>:<line>: ...") on failure.
std::vector<uint32_t> compileGlsl(const std::string& source, VkShaderStageFlagBits stage,
                                  const std::string& nameForErrors);

}  // namespace bounce::vk
