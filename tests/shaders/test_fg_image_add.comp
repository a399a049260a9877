#version 450
// Frame graph test: dst = texelFetch(src) + add, reading a sampled image.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, r32f) writeonly uniform image2D dst;
layout(push_constant) uniform Push { float add; };
void main() {
  ivec2 p = ivec2(gl_GlobalInvocationID.xy);
  if (all(lessThan(p, imageSize(dst)))) imageStore(dst, p, texelFetch(src, p, 0) + add);
}
