#version 450
// Multi-bounce gather over the block-compressed matrix, x in a uniform buffer (at most 4096
// patches): gi_gather.glsl.
#extension GL_GOOGLE_include_directive : require
#include "gi_gather.glsl"
