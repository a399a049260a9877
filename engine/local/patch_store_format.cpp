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

namespace {

// Every field of a version-1 header with its byte offset (patch_store_format.h), for both
// directions: visit(offset, field) on a const header to write it, on a header to read it.
template <class Header, class Visit>
void headerFields(Header& s, const Visit& visit) {
  visit(8, s.version);
  visit(12, s.headerBytes);
  visit(24, s.sceneHash);
  visit(32, s.params.patches.patchSize);
  visit(36, s.params.patches.targetCount);
  visit(40, s.params.patches.samplesPerPatch);
  visit(44, s.params.formFactors.raysPerPatch);
  visit(48, s.params.formFactors.seed);
  visit(52, s.patchesPerChunk);
  visit(56, s.patchCount);
  visit(60, s.chunkCount);
  visit(64, s.patchSize);
  visit(68, s.renderVertices);
  visit(72, s.renderTriangles);
  visit(80, s.formFactorNonZeros);
  visit(88, s.senderNonZeros);
  visit(96, s.residentChecksum);
  visit(104, s.vertexChecksum);
  visit(112, s.tableOffset);
  visit(120, s.tableChecksum);
}

template <class Chunk, class Visit>
void chunkEntryFields(Chunk& c, const Visit& visit) {
  visit(0, c.offset);
  visit(8, c.bytes);
  visit(16, c.checksum);
  visit(24, c.formFactorNonZeros);
  visit(32, c.senderNonZeros);
  visit(40, c.firstPatch);
  visit(44, c.patchCount);
}

// The two directions of a field.
struct Store {
  uint8_t* base;
  template <class T>
  void operator()(size_t offset, const T& v) const {
    storeLittle<T>(base + offset, v);
  }
};
struct Load {
  const uint8_t* base;
  template <class T>
  void operator()(size_t offset, T& v) const {
    v = loadLittle<T>(base + offset);
  }
};

}  // namespace

void encodeHeader(const StoreHeader& s, uint8_t* h) {
  std::memset(h, 0, kStoreHeaderBytes);
  std::memcpy(h, kStoreMagic, 8);
  headerFields(s, Store{h});
  storeLittle<uint64_t>(h + kStoreHeaderChecksumOffset, bake::bakeChecksum(h, kStoreHeaderBytes));
}

StoreHeader decodeHeader(const uint8_t* h) {
  StoreHeader s;
  headerFields(s, Load{h});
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

void encodeChunkEntry(const StoreChunk& c, uint8_t* e) { chunkEntryFields(c, Store{e}); }

StoreChunk decodeChunkEntry(const uint8_t* e) {
  StoreChunk c;
  chunkEntryFields(c, Load{e});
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
