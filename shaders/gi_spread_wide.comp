#version 450
// Patch irradiance to render vertices, H in a storage buffer (more than 4096 patches):
// gi_spread.glsl.
#define BOUNCE_SPREAD_H_STORAGE
#extension GL_GOOGLE_include_directive : require
#include "gi_spread.glsl"
