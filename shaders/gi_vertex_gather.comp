#version 450
// The vertex gather, B in a uniform buffer (at most 4096 patches): gi_vertex_gather.glsl.
#extension GL_GOOGLE_include_directive : require
#include "gi_vertex_gather.glsl"
