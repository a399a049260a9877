#version 450
// The vertex gather, B in a storage buffer (more than 4096 patches): gi_vertex_gather.glsl.
#define BOUNCE_VERTEX_GATHER_B_STORAGE
#extension GL_GOOGLE_include_directive : require
#include "gi_vertex_gather.glsl"
