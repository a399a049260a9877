#version 450
// Shadow maps, alpha-masked materials only: discard texels below the cutoff (leaves, chains).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(set = 0, binding = 0) uniform sampler2D baseColorTexture;
layout(push_constant) uniform Push { ShadowPush shadow; };
layout(location = 0) in vec2 vUv;

void main() {
  float alpha = shadow.baseColorCutoff.a * texture(baseColorTexture, vUv).a;
  if (alpha < uintBitsToFloat(shadow.flags.y)) discard;
}
