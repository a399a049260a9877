#version 450
// Frame graph test: history accumulation, cur = (valid ? prev : 0) + 1.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) readonly buffer Prev { float prev[]; };
layout(set = 0, binding = 1) writeonly buffer Cur { float cur[]; };
layout(push_constant) uniform Push { uint valid; uint count; };
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i < count) cur[i] = (valid != 0u ? prev[i] : 0.0) + 1.0;
}
