// The chroma bytes of the block-compressed matrix (engine/bake/compression.h): one per block
// row, low nibble r and high nibble b, each a signed 4-bit n whose multiplier is
// compression.h's kChroma[n & 15] (multiples of 1/1024: about 2^(n / 14)).
// The multiplier of signed nibble n, computed: round(2^(n / 14) * 1024) / 1024. Every such
// value lies at least 0.036 / 1024 from a rounding boundary (3.7e-5 relative), far above exp2's
// error, so this is bit for bit the CPU's table; on lavapipe a dynamically indexed constant
// array per block row cost the gather 40 % (Cornell 4.2k patches, 6.8 -> 9.6 ms).
float chromaMultiplier(uint nibble) {
  int n = int(nibble) - (nibble >= 8u ? 16 : 0);
  return floor(exp2(float(n) / 14.0) * 1024.0 + 0.5) / 1024.0;
}

// (r, 1, b) of block row `row` from the word holding its byte (byte row % 4).
vec3 blockRowChroma(uint word, uint row) {
  uint byte = (word >> (8u * (row % 4u))) & 0xffu;
  return vec3(chromaMultiplier(byte & 15u), 1.0, chromaMultiplier(byte >> 4u));
}
