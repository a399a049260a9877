#version 450
// Shadow maps: depth from a light's view (one cube face or one 2D map per draw set).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 inPosition;
layout(location = 2) in vec2 inUv;
layout(push_constant) uniform Push { ShadowPush shadow; };
layout(location = 0) out vec2 vUv;

void main() {
  vUv = inUv;
  gl_Position = shadow.viewProj * vec4(inPosition, 1.0);
}
