#version 450
// Temporal radiosity, once per frame before "gi temporal" (engine/bake/temporal.h): the
// relative change r of the primary radiosity since the last temporal frame, the blend a of
// this frame from it (the control law of temporal.h), and the vector the samples gather,
// y = (B0_t - (1 - a) B0_{t-1}) times the column colour factors (the samples decode entries
// without them, like the gather). One workgroup: a reduction over all patches, then y.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 256) in;

layout(set = 0, binding = 0, std430) readonly buffer Primary { vec4 b0[]; };        // this frame, padded
layout(set = 0, binding = 1, std430) readonly buffer Previous { vec4 previous[]; };  // history: B0, control
layout(set = 0, binding = 2, std430) writeonly buffer Current { vec4 current[]; };   // history: B0, control
layout(set = 0, binding = 3, std430) writeonly buffer Gathered { vec4 y[]; };        // padded
layout(set = 0, binding = 4, std430) readonly buffer ColumnColour { vec4 columnColour[]; };  // padded (0)

layout(push_constant) uniform Push { GiTemporalPush push; };

shared float sDiff[256], sNow[256], sBefore[256];
shared float sBlend;

float lum(vec3 v) { return (0.2126 * abs(v.x) + 0.7152 * abs(v.y)) + 0.0722 * abs(v.z); }

void main() {
  uint t = gl_LocalInvocationID.x;
  uint n = push.counts.x, P = push.counts.y;
  bool history = push.counts.z != 0u;
  float diff = 0.0, now = 0.0, before = 0.0;
  if (history) {
    for (uint j = t; j < n; j += 256u) {
      vec3 b = b0[j].rgb, p = previous[j].rgb;
      diff += lum(b - p);
      now += lum(b);
      before += lum(p);
    }
  }
  sDiff[t] = diff;
  sNow[t] = now;
  sBefore[t] = before;
  barrier();
  for (uint s = 128u; s > 0u; s >>= 1u) {
    if (t < s) {
      sDiff[t] += sDiff[t + s];
      sNow[t] += sNow[t + s];
      sBefore[t] += sBefore[t + s];
    }
    barrier();
  }
  if (t == 0u) {
    float a = 1.0, change = 0.0;
    if (history) {
      float d = max(sNow[0], sBefore[0]);
      change = d > 0.0 ? sDiff[0] / d : 0.0;
      float accumulated = previous[P].y;
      a = max(max(1.0 / (accumulated + 1.0), min(1.0, push.params.y * change)), 1.0 - push.params.x);
    }
    sBlend = a;
    current[P] = vec4(a, 1.0 / a, change, 0.0);
  }
  barrier();
  float keep = 1.0 - sBlend;
  for (uint j = t; j < P; j += 256u) {
    vec3 b = j < n ? b0[j].rgb : vec3(0.0);
    vec3 p = history && j < n ? previous[j].rgb : vec3(0.0);
    y[j] = vec4((history ? b - keep * p : b) * columnColour[j].rgb, 0.0);
    current[j] = vec4(b, 0.0);
  }
}
