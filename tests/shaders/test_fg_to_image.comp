#version 450
// Frame graph test: a buffer of width*height floats into an r32f storage image.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) readonly buffer In { float v[]; };
layout(set = 0, binding = 1, r32f) writeonly uniform image2D dst;
layout(push_constant) uniform Push { uint width; uint height; };
void main() {
  uvec2 p = gl_GlobalInvocationID.xy;
  if (p.x < width && p.y < height) imageStore(dst, ivec2(p), vec4(v[p.y * width + p.x]));
}
