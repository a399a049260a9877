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

// Radiosity GI (passes/radiosity/). Patch data lives in the bake's patch order (Morton order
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

// The block-compressed transport matrix (engine/bake/block_format.h; docs/bake-format.md), the
// one definition of its block layout. The matrix is cut into B x B blocks (B = 8 or 16; the last
// block row and column padded with zeros); blocks whose entries are all zero are not stored. A
// stored block (the bake file, CompressedMatrix::blockData) is BOUNCE_BLOCK_WORDS(B) uint32 words:
//   header, BOUNCE_BLOCK_HEADER_WORDS: the block's map as halves,
//     word 0: packHalf2x16(scale.r, scale.g)    word 1: packHalf2x16(scale.b, offset.r)
//     word 2: packHalf2x16(offset.g, offset.b)
//   codes, BOUNCE_BLOCK_CODE_WORDS(B): the B * B uint8 codes q, row-major, 4 per word, least
//     significant byte first (BOUNCE_BLOCK_ROW_CODE_WORDS(B) per block row)
//   chroma, BOUNCE_BLOCK_CHROMA_WORDS(B): one byte per block row, 4 per word, least significant
//     first: low nibble r, high nibble b, each a signed 4-bit n whose multiplier is 1 + n / 16
//     (gi_chroma.glsl; a zero byte is neutral)
// Entry (i, j) of a block, channel c, with t = q / 255 and chroma(i) = (r multiplier, 1, b multiplier):
//   rowColour_c(i) * columnColour_c(j) * globalScale * (scale_c * t^2 + offset_c * t) * chroma_c(i)
// On the GPU (the gather reads uvec4s, so every block starts on 16 bytes) a block is
// BOUNCE_GPU_BLOCK_WORDS(B) words: the header and a zero word (BOUNCE_GPU_BLOCK_HEADER_WORDS), the
// codes as stored, and the chroma words zero padded to one uvec4 (BOUNCE_GPU_BLOCK_CHROMA_WORDS).
#define BOUNCE_BLOCK_HEADER_WORDS 3u
#define BOUNCE_GPU_BLOCK_HEADER_WORDS 4u
#define BOUNCE_BLOCK_ROW_CODE_WORDS(B) ((B) / 4u)
#define BOUNCE_BLOCK_CODE_WORDS(B) ((B) * (B) / 4u)
#define BOUNCE_BLOCK_CHROMA_WORDS(B) ((B) / 4u)
#define BOUNCE_GPU_BLOCK_CHROMA_WORDS 4u
// Where the codes and the chroma words start in a block, stored and on the GPU.
#define BOUNCE_BLOCK_CODE_WORD BOUNCE_BLOCK_HEADER_WORDS
#define BOUNCE_BLOCK_CHROMA_WORD(B) (BOUNCE_BLOCK_HEADER_WORDS + BOUNCE_BLOCK_CODE_WORDS(B))
#define BOUNCE_GPU_BLOCK_CODE_WORD BOUNCE_GPU_BLOCK_HEADER_WORDS
#define BOUNCE_GPU_BLOCK_CHROMA_WORD(B) (BOUNCE_GPU_BLOCK_HEADER_WORDS + BOUNCE_BLOCK_CODE_WORDS(B))
#define BOUNCE_BLOCK_WORDS(B) (BOUNCE_BLOCK_CHROMA_WORD(B) + BOUNCE_BLOCK_CHROMA_WORDS(B))
#define BOUNCE_GPU_BLOCK_WORDS(B) (BOUNCE_GPU_BLOCK_CHROMA_WORD(B) + BOUNCE_GPU_BLOCK_CHROMA_WORDS)

// Temporal radiosity (passes/radiosity/temporal_gather.h; shaders/gi_temporal*.comp).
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
