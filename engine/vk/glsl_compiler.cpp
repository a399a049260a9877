#include "engine/vk/glsl_compiler.h"

#include <glslang/Public/ResourceLimits.h>
#include <glslang/Public/ShaderLang.h>
#include <glslang/SPIRV/GlslangToSpv.h>

#include <mutex>

#include "engine/error.h"

namespace bounce::vk {

namespace {

void initGlslangOnce() {
  // glslang's per-process tables; never finalised because other threads may still compile
  // during static destruction.
  static std::once_flag once;
  std::call_once(once, [] { glslang::InitializeProcess(); });
}

EShLanguage languageOf(VkShaderStageFlagBits stage, const std::string& name) {
  switch (stage) {
    case VK_SHADER_STAGE_VERTEX_BIT: return EShLangVertex;
    case VK_SHADER_STAGE_TESSELLATION_CONTROL_BIT: return EShLangTessControl;
    case VK_SHADER_STAGE_TESSELLATION_EVALUATION_BIT: return EShLangTessEvaluation;
    case VK_SHADER_STAGE_GEOMETRY_BIT: return EShLangGeometry;
    case VK_SHADER_STAGE_FRAGMENT_BIT: return EShLangFragment;
    case VK_SHADER_STAGE_COMPUTE_BIT: return EShLangCompute;
    default: throw Error("shader '" + name + "': unsupported stage " + std::to_string(int(stage)));
  }
}

}  // namespace

std::vector<uint32_t> compileGlsl(const std::string& source, VkShaderStageFlagBits stage,
                                  const std::string& nameForErrors) {
  initGlslangOnce();
  const EShLanguage language = languageOf(stage, nameForErrors);

  glslang::TShader shader(language);
  const char* text = source.c_str();
  const int length = int(source.size());
  const char* name = nameForErrors.c_str();  // glslang prints it in place of "0:" in the log
  shader.setStringsWithLengthsAndNames(&text, &length, &name, 1);
  shader.setEnvInput(glslang::EShSourceGlsl, language, glslang::EShClientVulkan, 100);
  shader.setEnvClient(glslang::EShClientVulkan, glslang::EShTargetVulkan_1_2);
  shader.setEnvTarget(glslang::EShTargetSpv, glslang::EShTargetSpv_1_5);
  shader.setEntryPoint("main");

  const auto messages = EShMessages(EShMsgSpvRules | EShMsgVulkanRules);
  if (!shader.parse(GetDefaultResources(), 450, ENoProfile, false, false, messages))
    throw Error("GLSL compile of '" + nameForErrors + "' failed:\n" + shader.getInfoLog() +
                shader.getInfoDebugLog());

  glslang::TProgram program;
  program.addShader(&shader);
  if (!program.link(messages))
    throw Error("GLSL link of '" + nameForErrors + "' failed:\n" + program.getInfoLog() +
                program.getInfoDebugLog());

  std::vector<uint32_t> spirv;
  spv::SpvBuildLogger logger;
  glslang::SpvOptions options;
  options.generateDebugInfo = false;
  options.disableOptimizer = true;  // the driver optimises; keeps compile time low
  glslang::GlslangToSpv(*program.getIntermediate(language), spirv, &logger, &options);
  if (spirv.empty())
    throw Error("SPIR-V generation for '" + nameForErrors + "' failed:\n" + logger.getAllMessages());
  return spirv;
}

}  // namespace bounce::vk
