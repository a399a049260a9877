#pragma once
// Scene-linear -> display conversion through OpenColorIO (config: ocio_config.h), on the CPU
// and as GLSL for the display pass. Both paths run the same OCIO ops; GPU and CPU agree to
// about 1e-4 (tests/vulkan/colour_gpu.cpp).
//
// Exposure is a plain multiply of RGB by 2^EV before the OCIO function, not an OCIO
// ExposureContrastTransform with a dynamic property: it changes per frame without a new
// shader either way, but the multiply keeps applyCpu const and thread-safe (OCIO's dynamic
// properties live in the processor), gives a uniform block whose layout bounce owns, and is
// bit-identical on both paths. Exposure applies to every view, Raw included. Alpha passes
// through untouched.
//
// GPU binding contract (glslFunction):
//   * The text is valid inside a "#version 450" Vulkan shader (compile with
//     bounce::vk::compileGlsl or glslangValidator); it declares no inputs/outputs.
//   * It defines
//       vec4 bounceDisplay(vec4 linearRGBA, float exposureScale)  // exposureScale = 2^EV
//     and, unless GlslOptions::paramsBlock is false,
//       layout(set = options.set, binding = options.binding, std140)
//           uniform BounceDisplayParams { float exposureScale; } bounceDisplayParams;
//       vec4 bounceDisplay(vec4 linearRGBA)  // uses bounceDisplayParams.exposureScale
//     Defaults: set 0, binding 8. bounce pipelines have a single push-descriptor set, set 0
//     (engine/vk/pipeline.h); binding 8 keeps clear of a pass's own bindings 0..7. Push a
//     VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER holding DisplayParams (16 bytes) there, visible to
//     the stage that calls bounceDisplay. A pass that already has the exposure elsewhere
//     (push constants, its frame uniforms) sets paramsBlock = false and calls the
//     two-argument form.
//   * No LUT textures and no other uniforms: every view of the config is analytic. The
//     constructor throws bounce::Error if OCIO ever asks for either, so a config change
//     cannot silently produce a shader that misses resources.
//   * All other global names start with bounce_ocio_ or bounceOcio.
#include <cstddef>
#include <cstdint>
#include <string>

#include <OpenColorIO/OpenColorIO.h>

namespace bounce::colour {

// std140 layout of uniform block BounceDisplayParams.
struct DisplayParams {
  float exposureScale = 1.0f;  // 2^EV
  float pad[3] = {};
};
static_assert(sizeof(DisplayParams) == 16);

DisplayParams displayParams(float exposureEV);

struct GlslOptions {
  uint32_t set = 0;
  uint32_t binding = 8;
  bool paramsBlock = true;  // declare BounceDisplayParams and bounceDisplay(vec4)
};

class DisplayTransform {
 public:
  // view: one of displayViews() ("Standard", "ACES", "Raw"); throws bounce::Error otherwise.
  explicit DisplayTransform(std::string view = "Standard");

  const std::string& view() const { return view_; }

  // In place: rgba holds `pixels` RGBA float pixels, scene-linear in, display-encoded out.
  // Thread-safe.
  void applyCpu(float* rgba, size_t pixels, float exposureEV) const;

  // GLSL source for a Vulkan shader; see the binding contract above.
  std::string glslFunction(const GlslOptions& options = {}) const;

 private:
  std::string view_;
  OCIO_NAMESPACE::ConstCPUProcessorRcPtr cpu_;
  std::string ocioGlsl_;  // defines vec4 bounceOcioDisplay(vec4)
};

}  // namespace bounce::colour
