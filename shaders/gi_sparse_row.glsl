// One row of F's non-zeros (CSR) times a vector: sum_k F_ij B_j over the row's entries in
// ascending column order, as bake::referenceIndirect and bake::multiplyTransport sum. The
// includer declares `rowStart` (uint per row + 1, storage) and `entries` (usamplerBuffer,
// RG32UI: column, float bits of F_ij, this dispatch's view starting at entry `first`); B is
// read through a uniform texel buffer (on lavapipe a texel fetch at addresses that differ
// between invocations is one vectorised gather, a storage-buffer load a loop over the lanes).
#ifndef BOUNCE_GI_SPARSE_ROW_GLSL
#define BOUNCE_GI_SPARSE_ROW_GLSL
vec3 sparseRowTimes(uint row, uint first, samplerBuffer b) {
  vec3 sum = vec3(0);
  int end = int(rowStart[row + 1u] - first);
  for (int k = int(rowStart[row] - first); k < end; ++k) {
    uvec2 e = texelFetch(entries, k).rg;
    sum += uintBitsToFloat(e.y) * texelFetch(b, int(e.x)).rgb;
  }
  return sum;
}
#endif
