// The chroma bytes of the block-compressed matrix (engine/bake/compression.h): one per block
// row, low nibble r and high nibble b, each a signed 4-bit index into kChroma (the same floats
// as compression.h's kChroma, multiples of 1/1024: about 2^(n / 14)).
const float kChroma[16] = float[16](1.0, 1.05078125, 1.1044921875, 1.16015625, 1.21875, 1.28125, 1.345703125,
                                    1.4140625, 0.6728515625, 0.70703125, 0.7431640625, 0.7802734375, 0.8203125,
                                    0.8623046875, 0.9052734375, 0.9521484375);

// (r, 1, b) of block row `row` from the word holding its byte (byte row % 4).
vec3 blockRowChroma(uint word, uint row) {
  uint byte = (word >> (8u * (row % 4u))) & 0xffu;
  return vec3(kChroma[byte & 15u], 1.0, kChroma[byte >> 4u]);
}
