#version 450
// Multi-bounce gather over the block-compressed matrix, x through a texel buffer (more than
// 4096 patches): gi_gather.glsl.
#define BOUNCE_GATHER_X_TEXEL
#extension GL_GOOGLE_include_directive : require
#include "gi_gather.glsl"
