// Body of the multi-bounce gather over the block-compressed transport matrix (the GPU block
// layout: shared.h, docs/bake-format.md): H = T B0. gi_gather.comp reads x from a uniform buffer (up to
// 4096 patches), gi_gather_wide.comp (BOUNCE_GATHER_X_TEXEL) through a uniform texel buffer
// (on lavapipe both are vectorised gathers; a storage buffer would be a loop over the lanes).
// A dispatch covers the block rows from first row counts.z on and sees the block data from
// uvec4 counts.w on (texel buffers are limited to maxTexelBufferElements, so large matrices
// come in chunks).
//
// Shaped for lavapipe, where a load whose address differs between invocations costs a loop
// over the 8 SIMD lanes (storage buffers) or one vectorised gather (uniform and texel buffers),
// so the block data is read through a uniform texel buffer (25-40 % faster than a storage
// buffer: Cornell 4.2k patches 9.3 -> 6.5 ms, Sponza 5k 11-13.5 -> 7.7-9.6 ms). Each invocation sums
// kGatherRows rows of one block row (rows sub, sub + B / kGatherRows, ...), so the 3 x B
// loads of x per block serve all of them, and reads x through a uniform buffer where it fits.
// Every row's sum runs in the same order as with one row per invocation.
#include "shared.h"
#include "gi_chroma.glsl"

const uint kGatherRows = 8u;  // passes/radiosity/matrix_gather.cpp: kGatherRows (block sizes are multiples)

layout(local_size_x = 16) in;

layout(set = 0, binding = 0, std430) readonly buffer RowStart { uint blockRowStart[]; };
layout(set = 0, binding = 1, std430) readonly buffer Column { uint blockColumn[]; };
// Blocks in the GPU layout (BOUNCE_GPU_BLOCK_*: the header uvec4, the codes, the chroma uvec4),
// so a block starts on 16 bytes and a 16-wide row is one uvec4 (bake::gpuBlockWords).
layout(set = 0, binding = 2) uniform usamplerBuffer blockData;  // RGBA32UI
// x = B0 * column colour factors (written by gi inject), padded to whole blocks.
#ifdef BOUNCE_GATHER_X_TEXEL
layout(set = 0, binding = 3) uniform samplerBuffer xTexel;  // RGBA32F
#define X(i) texelFetch(xTexel, int(i))
#else
layout(set = 0, binding = 3, std140) uniform Scaled { vec4 x[4096]; };  // 64 KiB bound
#define X(i) x[i]
#endif
layout(set = 0, binding = 4, std430) writeonly buffer Irradiance { vec4 h[]; };
layout(set = 0, binding = 5, std430) readonly buffer RowColour { vec4 rowColour[]; };

// counts = (patches, block size B, first row (a block row's first), first uvec4 of the binding)
layout(push_constant) uniform Push { GiPush push; };

// B is 16 or 8, a constant once inlined (main), so the loops unroll and every code word is a
// fixed component of a row's uvec4.
void gatherRows(uint B) {
  uint stride = B / kGatherRows;  // invocations per block row
  uint g = gl_GlobalInvocationID.x;
  uint blockRow = push.counts.z / B + g / stride;
  uint sub = g % stride;
  uint firstRow = blockRow * B;
  if (firstRow >= push.counts.x) return;
  uint quadsPerBlock = BOUNCE_GPU_BLOCK_WORDS(B) / 4u;
  vec3 sum[kGatherRows];
  for (uint r = 0u; r < kGatherRows; ++r) sum[r] = vec3(0);
  for (uint k = blockRowStart[blockRow]; k < blockRowStart[blockRow + 1u]; ++k) {
    uint base = k * quadsPerBlock - push.counts.w;
    uvec4 header = texelFetch(blockData, int(base));
    vec2 w0 = unpackHalf2x16(header.x), w1 = unpackHalf2x16(header.y), w2 = unpackHalf2x16(header.z);
    vec3 scale = vec3(w0, w1.x), offset = vec3(w1.y, w2);
    uint col0 = blockColumn[k] * B;
    uvec4 codes[kGatherRows];  // the uvec4 holding each row's codes (B = 8: two rows share one)
    for (uint r = 0u; r < kGatherRows; ++r) {
      uint word = BOUNCE_GPU_BLOCK_CODE_WORD + (sub + r * stride) * BOUNCE_BLOCK_ROW_CODE_WORDS(B);
      codes[r] = texelFetch(blockData, int(base + word / 4u));
    }
    vec3 accU[kGatherRows], accT[kGatherRows];  // sum u x and sum t x, u = t^2, t = q / 255
    for (uint r = 0u; r < kGatherRows; ++r) {
      accU[r] = vec3(0);
      accT[r] = vec3(0);
    }
    for (uint w = 0u; w < B / 4u; ++w) {
      uint col = col0 + 4u * w;
      vec3 x0 = X(col).rgb, x1 = X(col + 1u).rgb, x2 = X(col + 2u).rgb, x3 = X(col + 3u).rgb;
      for (uint r = 0u; r < kGatherRows; ++r) {
        uint inBlock = sub + r * stride;
        uint word = B == 16u ? w : (inBlock & 1u) * 2u + w;  // B = 8: stride 1, inBlock = r
        vec4 t = vec4(unpackUnorm4x8(codes[r][word]));
        vec4 u = t * t;
        accU[r] += u.x * x0 + u.y * x1 + u.z * x2 + u.w * x3;
        accT[r] += t.x * x0 + t.y * x1 + t.z * x2 + t.w * x3;
      }
    }
    uvec4 chroma = texelFetch(blockData, int(base + BOUNCE_GPU_BLOCK_CHROMA_WORD(B) / 4u));
    for (uint r = 0u; r < kGatherRows; ++r) {
      uint inBlock = sub + r * stride;
      sum[r] += blockRowChroma(chroma[inBlock / 4u], inBlock) * (scale * accU[r] + offset * accT[r]);
    }
  }
  for (uint r = 0u; r < kGatherRows; ++r) {
    uint row = firstRow + sub + r * stride;
    if (row < push.counts.x) h[row] = vec4(rowColour[row].rgb * sum[r] * push.scale.x, 0.0);
  }
}

void main() {
  if (push.counts.y == 16u)
    gatherRows(16u);
  else
    gatherRows(8u);
}
