// The bytes of a patch store (patch_store_format.h): header fields, chunk layout and table
// entries, and the parameters' differences.
#include "engine/local/patch_store_format.h"

#include <cstring>

#include "engine/bake/bake_file.h"
#include "engine/bake/bake_file_bytes.h"
#include "engine/bake/bake_file_check.h"

namespace bounce::local::detail {

using bake::detail::loadLittle;
using bake::detail::storeLittle;

void encodeHeader(const StoreHeader& s, uint8_t* h) {
  std::memset(h, 0, kStoreHeaderBytes);
  std::memcpy(h, kStoreMagic, 8);
  storeLittle<uint32_t>(h + 8, s.version);
  storeLittle<uint32_t>(h + 12, kStoreHeaderBytes);
  storeLittle<uint64_t>(h + 24, s.sceneHash);
  storeLittle<float>(h + 32, s.params.patches.patchSize);
  storeLittle<uint32_t>(h + 36, s.params.patches.targetCount);
  storeLittle<uint32_t>(h + 40, s.params.patches.samplesPerPatch);
  storeLittle<uint32_t>(h + 44, s.params.formFactors.raysPerPatch);
  storeLittle<uint32_t>(h + 48, s.params.formFactors.seed);
  storeLittle<uint32_t>(h + 52, s.patchesPerChunk);
  storeLittle<uint32_t>(h + 56, s.patchCount);
  storeLittle<uint32_t>(h + 60, s.chunkCount);
  storeLittle<float>(h + 64, s.patchSize);
  storeLittle<uint32_t>(h + 68, s.renderVertices);
  storeLittle<uint32_t>(h + 72, s.renderTriangles);
  storeLittle<uint64_t>(h + 80, s.formFactorNonZeros);
  storeLittle<uint64_t>(h + 88, s.senderNonZeros);
  storeLittle<uint64_t>(h + 96, s.residentChecksum);
  storeLittle<uint64_t>(h + 104, s.vertexChecksum);
  storeLittle<uint64_t>(h + 112, s.tableOffset);
  storeLittle<uint64_t>(h + 120, s.tableChecksum);
  storeLittle<uint64_t>(h + kStoreHeaderChecksumOffset, bake::bakeChecksum(h, kStoreHeaderBytes));
}

StoreHeader decodeHeader(const uint8_t* h) {
  StoreHeader s;
  s.version = loadLittle<uint32_t>(h + 8);
  s.headerBytes = loadLittle<uint32_t>(h + 12);
  s.sceneHash = loadLittle<uint64_t>(h + 24);
  s.params.patches.patchSize = loadLittle<float>(h + 32);
  s.params.patches.targetCount = loadLittle<uint32_t>(h + 36);
  s.params.patches.samplesPerPatch = loadLittle<uint32_t>(h + 40);
  s.params.formFactors.raysPerPatch = loadLittle<uint32_t>(h + 44);
  s.params.formFactors.seed = loadLittle<uint32_t>(h + 48);
  s.patchesPerChunk = loadLittle<uint32_t>(h + 52);
  s.patchCount = loadLittle<uint32_t>(h + 56);
  s.chunkCount = loadLittle<uint32_t>(h + 60);
  s.patchSize = loadLittle<float>(h + 64);
  s.renderVertices = loadLittle<uint32_t>(h + 68);
  s.renderTriangles = loadLittle<uint32_t>(h + 72);
  s.formFactorNonZeros = loadLittle<uint64_t>(h + 80);
  s.senderNonZeros = loadLittle<uint64_t>(h + 88);
  s.residentChecksum = loadLittle<uint64_t>(h + 96);
  s.vertexChecksum = loadLittle<uint64_t>(h + 104);
  s.tableOffset = loadLittle<uint64_t>(h + 112);
  s.tableChecksum = loadLittle<uint64_t>(h + 120);
  return s;
}

ChunkLayout chunkLayout(uint32_t n, uint32_t samplesPerPatch, uint64_t f, uint64_t s) {
  ChunkLayout l;
  l.patches = 0;
  l.samples = l.patches + uint64_t(n) * kChunkPatchBytes;
  l.formFactorStarts = l.samples + uint64_t(n) * samplesPerPatch * kSampleBytes;
  l.senderStarts = l.formFactorStarts + 4 * (uint64_t(n) + 1);
  l.formFactorColumns = l.senderStarts + 4 * (uint64_t(n) + 1);
  l.formFactorValues = l.formFactorColumns + 4 * f;
  l.senderColumns = l.formFactorValues + 4 * f;
  l.senderValues = l.senderColumns + 4 * s;
  l.bytes = l.senderValues + 4 * s;
  return l;
}

void encodeChunkEntry(const StoreChunk& c, uint8_t* e) {
  storeLittle<uint64_t>(e, c.offset);
  storeLittle<uint64_t>(e + 8, c.bytes);
  storeLittle<uint64_t>(e + 16, c.checksum);
  storeLittle<uint64_t>(e + 24, c.formFactorNonZeros);
  storeLittle<uint64_t>(e + 32, c.senderNonZeros);
  storeLittle<uint32_t>(e + 40, c.firstPatch);
  storeLittle<uint32_t>(e + 44, c.patchCount);
}

StoreChunk decodeChunkEntry(const uint8_t* e) {
  StoreChunk c;
  c.offset = loadLittle<uint64_t>(e);
  c.bytes = loadLittle<uint64_t>(e + 8);
  c.checksum = loadLittle<uint64_t>(e + 16);
  c.formFactorNonZeros = loadLittle<uint64_t>(e + 24);
  c.senderNonZeros = loadLittle<uint64_t>(e + 32);
  c.firstPatch = loadLittle<uint32_t>(e + 40);
  c.patchCount = loadLittle<uint32_t>(e + 44);
  return c;
}

std::string paramDifferences(const StoreParams& made, const StoreParams& asked) {
  using bake::detail::floatText;
  std::string out;
  auto differ = [&](const std::string& was, const std::string& now) {
    if (!out.empty()) out += "; ";
    out += "made for " + was + ", " + now + " asked";
  };
  auto request = [](const bake::PatchOptions& o) {
    return o.patchSize != 0 ? "patch size " + floatText(o.patchSize) : std::to_string(o.targetCount) + " patches";
  };
  const bake::PatchOptions &m = made.patches, &a = asked.patches;
  if (std::memcmp(&m.patchSize, &a.patchSize, sizeof(float)) != 0 ||
      (m.patchSize == 0 && m.targetCount != a.targetCount))
    differ(request(m), request(a));
  if (m.samplesPerPatch != a.samplesPerPatch)
    differ(std::to_string(m.samplesPerPatch) + " samples per patch", std::to_string(a.samplesPerPatch));
  if (made.formFactors.raysPerPatch != asked.formFactors.raysPerPatch)
    differ(std::to_string(made.formFactors.raysPerPatch) + " rays per patch",
           std::to_string(asked.formFactors.raysPerPatch));
  if (made.formFactors.seed != asked.formFactors.seed)
    differ("seed " + std::to_string(made.formFactors.seed), std::to_string(asked.formFactors.seed));
  return out;
}

}  // namespace bounce::local::detail
