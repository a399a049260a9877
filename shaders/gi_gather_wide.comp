#version 450
// Multi-bounce gather over the block-compressed matrix, x in a storage buffer (more than 4096
// patches): gi_gather.glsl.
#define BOUNCE_GATHER_X_STORAGE
#extension GL_GOOGLE_include_directive : require
#include "gi_gather.glsl"
