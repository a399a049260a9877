#include "engine/bake/block_format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/gtc/packing.hpp>

#include "engine/error.h"

namespace bounce::bake {
namespace {

bool finiteHalf(uint32_t bits16) { return ((bits16 >> 10) & 0x1f) != 0x1f; }

std::string floatText(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

std::string checkBlockRowStarts(const CompressedMatrix& m) {
  const std::vector<uint32_t>& start = m.blockRowStart;
  if (start.size() != uint64_t(m.blockRows) + 1)
    return "blockRowStart has " + std::to_string(start.size()) + " entries, expected " +
           std::to_string(uint64_t(m.blockRows) + 1);
  if (start.front() != 0) return "blockRowStart[0] is " + std::to_string(start.front()) + ", not 0";
  for (size_t i = 1; i < start.size(); ++i)
    if (start[i] < start[i - 1]) return "blockRowStart decreases at " + std::to_string(i);
  if (start.back() != m.blockColumn.size())
    return "blockRowStart ends at " + std::to_string(start.back()) + ", the data has " +
           std::to_string(m.blockColumn.size());
  return "";
}

std::string checkBlocks(const CompressedMatrix& m) {
  for (size_t k = 0; k < m.blockColumn.size(); ++k)
    if (m.blockColumn[k] >= m.blockRows)
      return "block " + std::to_string(k) + " has column " + std::to_string(m.blockColumn[k]) + " of " +
             std::to_string(m.blockRows);
  if (m.blockData.size() != m.blockCount() * m.wordsPerBlock())
    return "block data has " + std::to_string(m.blockData.size()) + " words for " + std::to_string(m.blockCount()) +
           " blocks of " + std::to_string(m.wordsPerBlock());
  for (uint64_t k = 0; k < m.blockCount(); ++k) {
    const uint32_t* w = m.blockWords(k);
    for (uint32_t i = 0; i < BOUNCE_BLOCK_HEADER_WORDS; ++i)
      if (!(finiteHalf(w[i] & 0xffff) && finiteHalf(w[i] >> 16)))
        return "block " + std::to_string(k) + " has a non-finite scale or offset";
  }
  return "";
}

std::string checkColourFactors(const CompressedMatrix& m) {
  if (m.rowColour.size() != size_t(m.n) * 4 || m.columnColour.size() != size_t(m.n) * 4)
    return "colour factors for " + std::to_string(m.rowColour.size() / 4) + " rows and " +
           std::to_string(m.columnColour.size() / 4) + " columns, not " + std::to_string(m.n);
  for (const std::vector<float>* f : {&m.rowColour, &m.columnColour})
    if (!std::all_of(f->begin(), f->end(), [](float v) { return std::isfinite(v) && v >= 0; }))
      return "a colour factor is negative or not finite";
  return "";
}

}  // namespace

BlockMap decodeBlockMap(const uint32_t* words) {
  const glm::vec2 w0 = glm::unpackHalf2x16(words[0]), w1 = glm::unpackHalf2x16(words[1]),
                  w2 = glm::unpackHalf2x16(words[2]);
  return {glm::vec3(w0.x, w0.y, w1.x), glm::vec3(w1.y, w2.x, w2.y)};
}

void encodeBlockMap(const BlockMap& map, uint32_t* words) {
  words[0] = glm::packHalf2x16({map.scale.r, map.scale.g});
  words[1] = glm::packHalf2x16({map.scale.b, map.offset.r});
  words[2] = glm::packHalf2x16({map.offset.g, map.offset.b});
}

glm::vec3 blockRowChroma(const uint32_t* words, uint32_t blockSize, uint32_t row) {
  const uint32_t byte = (words[BOUNCE_BLOCK_CHROMA_WORD(blockSize) + row / 4] >> (8 * (row % 4))) & 0xffu;
  return {chromaMultiplier(byte), 1.0f, chromaMultiplier(byte >> 4)};
}

std::string validate(const CompressedMatrix& m) {
  if (m.blockSize != 8 && m.blockSize != 16) return "block size " + std::to_string(m.blockSize) + ", expected 8 or 16";
  if (m.blockRows != (uint64_t(m.n) + m.blockSize - 1) / m.blockSize)
    return std::to_string(m.blockRows) + " block rows for " + std::to_string(m.n) + " patches";
  if (!(std::isfinite(m.globalScale) && m.globalScale > 0)) return "global scale " + floatText(m.globalScale);
  if (std::string e = checkBlockRowStarts(m); !e.empty()) return e;
  if (std::string e = checkBlocks(m); !e.empty()) return e;
  return checkColourFactors(m);
}

std::vector<uint32_t> gpuBlockWords(const CompressedMatrix& m) {
  if (std::string problem = validate(m); !problem.empty()) throw Error("GPU block layout: " + problem);
  const uint32_t B = m.blockSize, gpuWords = gpuWordsPerBlock(B);
  std::vector<uint32_t> out(m.blockCount() * gpuWords, 0);
  for (uint64_t k = 0; k < m.blockCount(); ++k) {
    const uint32_t* stored = m.blockWords(k);
    uint32_t* gpu = out.data() + k * gpuWords;
    std::copy_n(stored, BOUNCE_BLOCK_HEADER_WORDS, gpu);
    std::copy_n(stored + BOUNCE_BLOCK_CODE_WORD, BOUNCE_BLOCK_CODE_WORDS(B), gpu + BOUNCE_GPU_BLOCK_CODE_WORD);
    std::copy_n(stored + BOUNCE_BLOCK_CHROMA_WORD(B), BOUNCE_BLOCK_CHROMA_WORDS(B),
                gpu + BOUNCE_GPU_BLOCK_CHROMA_WORD(B));
  }
  return out;
}

}  // namespace bounce::bake
