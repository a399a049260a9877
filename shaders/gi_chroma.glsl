// The chroma bytes of the block-compressed matrix (shared.h, docs/bake-format.md): one per block
// row, low nibble r and high nibble b, each a signed 4-bit n.
// The multiplier of signed nibble n: 1 + n / 16, exact in float, as engine/bake/block_format.h's
// chromaMultiplier (a dynamically indexed constant array per block row cost the lavapipe
// gather 40 %).
float chromaMultiplier(uint nibble) {
  int n = int(nibble) - (nibble >= 8u ? 16 : 0);
  return float(n) * 0.0625 + 1.0;
}

// (r, 1, b) of block row `row` from the word holding its byte (byte row % 4).
vec3 blockRowChroma(uint word, uint row) {
  uint byte = (word >> (8u * (row % 4u))) & 0xffu;
  return vec3(chromaMultiplier(byte & 15u), 1.0, chromaMultiplier(byte >> 4u));
}
