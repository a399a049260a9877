// Layouts and constants shared by GLSL and C++ (std140 / std430 compatible: vec4 and mat4
// members only). Included by the shaders and by passes/.
#ifndef BOUNCE_SHADERS_SHARED_H
#define BOUNCE_SHADERS_SHARED_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace bounce::gpu {
using vec2 = glm::vec2;
using vec3 = glm::vec3;
using vec4 = glm::vec4;
using uvec4 = glm::uvec4;
using mat4 = glm::mat4;
using uint = uint32_t;
#endif

#define BOUNCE_LIGHT_POINT 0
#define BOUNCE_LIGHT_SPOT 1
#define BOUNCE_LIGHT_DIRECTIONAL 2
#define BOUNCE_LIGHT_AREA 3

#define BOUNCE_MAX_LIGHTS 16
#define BOUNCE_MAX_SHADOW_CUBES 4
#define BOUNCE_MAX_SHADOW_2D 4

#define BOUNCE_SHADOW_NONE 0
#define BOUNCE_SHADOW_CUBE 1
#define BOUNCE_SHADOW_2D 2

// Flags in FrameUniforms::counts.y
#define BOUNCE_FRAME_INDIRECT 1u

// Flags in MaterialPush::flags
#define BOUNCE_MATERIAL_TEXTURED 1u
#define BOUNCE_MATERIAL_MASK 2u
#define BOUNCE_MATERIAL_DOUBLE_SIDED 4u

struct GpuLight {
  vec4 position;      // xyz world position (area: centre), w: BOUNCE_LIGHT_*
  vec4 direction;     // xyz direction light travels (area: emitting normal), w: range (0: infinite)
  vec4 radiance;      // rgb: colour * intensity (area: emitted radiance), w: area
  vec4 cone;          // x: cos outer, y: cos inner, z: shadow layer (cube index or 2D layer), w: BOUNCE_SHADOW_*
  vec4 extentU;       // area: half-edge vectors (corners = centre +- U +- V)
  vec4 extentV;
  mat4 shadowMatrix;  // 2D shadows: world -> shadow clip space
  vec4 shadowParams;  // x: near, y: far (cube), z: normal offset (world units), w: texel size
};

struct FrameUniforms {
  mat4 viewProj;
  vec4 cameraPosition;  // xyz, w: exposure scale (unused by forward)
  uvec4 counts;         // x: light count, y: BOUNCE_FRAME_* flags
  vec4 params;          // reserved
  GpuLight lights[BOUNCE_MAX_LIGHTS];
};

struct MaterialPush {
  vec4 baseColor;  // linear factor
  vec4 emissive;   // rgb radiance, w: alpha cutoff
  uvec4 flags;     // x: BOUNCE_MATERIAL_*
};

struct ShadowPush {
  mat4 viewProj;
  vec4 baseColorCutoff;  // rgb unused, a: alpha factor; w (in flags) cutoff
  uvec4 flags;           // x: BOUNCE_MATERIAL_*, y: cutoff as float bits
};

struct DisplayPush {
  vec4 params;  // x: exposure scale (2^EV), y: output width, z: output height
};

// Radiosity GI (passes/radiosity.*). Patch data lives in the bake's patch order (Morton order
// of the centres), which is also the order of the transport matrix's rows and columns.
struct GiPatch {
  vec4 albedo;    // rgb mean albedo
  vec4 emission;  // rgb emitted radiosity (not counting analytic area lights)
};

struct GiSample {  // a light-injection point on a patch
  vec4 position;
  vec4 normal;
};

struct GiVertexWeights {  // up to 4 patches lighting a render vertex
  uvec4 patches;
  vec4 weights;
};

// counts: x = patches, y = samples per patch / block size / padded row length,
//         z = first row of this dispatch, w = first block (compressed) of this dispatch
// scale:  x = matrix global scale
struct GiPush {
  uvec4 counts;
  vec4 scale;
};

// Temporal radiosity (passes/radiosity.h, TemporalGather; shaders/gi_temporal*.comp).
// gi temporal prep:  counts = (patches, padded count P, history valid, 0), params = (w, change gain, 0, 0)
// gi temporal:       counts = (patches, block size, first row, first block word of the binding),
//                    sampling = (Q, seed, frame, first alias entry of the binding),
//                    extra = (P, history valid, 0, 0), params = (matrix global scale, 0, 0, 0)
// The temporal state buffer holds B0 of the frame in [0, P) and the control (a, n, r, 0) at P.
struct GiTemporalPush {
  uvec4 counts;
  uvec4 sampling;
  uvec4 extra;
  vec4 params;
};

#ifdef __cplusplus
}  // namespace bounce::gpu
#endif
#endif
