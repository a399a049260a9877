#version 450
// Patch irradiance to render vertices, H in a uniform buffer (at most 4096 patches):
// gi_spread.glsl.
#extension GL_GOOGLE_include_directive : require
#include "gi_spread.glsl"
