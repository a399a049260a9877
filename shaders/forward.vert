#version 450
// Forward shading, vertex stage: world-space vertices (node transforms are baked at load).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inUv;

layout(set = 0, binding = 0) uniform Frame { FrameUniforms frame; };
// Indirect irradiance per vertex (RGB, W/m^2-like scene units), written by the GI passes;
// all zero until a GI method fills it.
layout(set = 0, binding = 1, std430) readonly buffer Indirect { vec4 indirect[]; };

layout(location = 0) out vec3 vPosition;
layout(location = 1) out vec3 vNormal;
layout(location = 2) out vec2 vUv;
layout(location = 3) out vec3 vIndirect;

void main() {
  vPosition = inPosition;
  vNormal = inNormal;
  vUv = inUv;
  vIndirect = (frame.counts.y & BOUNCE_FRAME_INDIRECT) != 0u ? indirect[gl_VertexIndex].rgb : vec3(0);
  gl_Position = frame.viewProj * vec4(inPosition, 1.0);
}
