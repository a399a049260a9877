#version 450
// Frame graph test: v[i] = i * scale + offset.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) writeonly buffer Out { float v[]; };
layout(push_constant) uniform Push { float scale; float offset; uint count; };
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i < count) v[i] = float(i) * scale + offset;
}
