#pragma once
// The bytes of a patch store (private to engine/local; the layout is in patch_store.h and
// docs/local-store.md): the header's fields, a chunk's internal layout and its table entry, and
// what differs between two sets of parameters - what the writer (store_bake.h) and the reader
// (PatchStore) share.
#include <cstdint>
#include <string>

#include "engine/local/patch_store.h"

namespace bounce::local::detail {

constexpr char kStoreMagic[8] = {'B', 'O', 'U', 'N', 'C', 'E', 'S', 'T'};
// magic, version, header bytes, header checksum: the part every version shares, so any build
// tells a damaged header (Corrupt) from one of another version (Stale).
constexpr size_t kStorePrefixBytes = 24;
constexpr uint32_t kMaxStoreHeaderBytes = 4096;

// The fields of a version-1 header (byte offsets in the comments).
struct StoreHeader {
  uint32_t version = kStoreVersion;      //  8
  uint32_t headerBytes = kStoreHeaderBytes;  // 12
  uint64_t sceneHash = 0;                // 24
  StoreParams params;                    // 32 patchSize f32, 36 targetCount, 40 samplesPerPatch,
                                         // 44 raysPerPatch, 48 seed
  uint32_t patchesPerChunk = 0;          // 52
  uint32_t patchCount = 0;               // 56
  uint32_t chunkCount = 0;               // 60
  float patchSize = 0;                   // 64 (the size used)
  uint32_t renderVertices = 0;           // 68
  uint32_t renderTriangles = 0;          // 72, then 76 u32 zero
  uint64_t formFactorNonZeros = 0;       // 80
  uint64_t senderNonZeros = 0;           // 88
  uint64_t residentChecksum = 0;         // 96
  uint64_t vertexChecksum = 0;           // 104
  uint64_t tableOffset = 0;              // 112
  uint64_t tableChecksum = 0;            // 120

  uint64_t residentOffset() const { return kStoreHeaderBytes; }
  uint64_t residentBytes() const { return uint64_t(patchCount) * kResidentPatchBytes; }
  uint64_t vertexOffset() const { return residentOffset() + residentBytes(); }
  uint64_t vertexBytes() const { return uint64_t(renderVertices) * kVertexWeightBytes; }
  uint64_t firstChunkOffset() const { return vertexOffset() + vertexBytes(); }
  uint64_t tableBytes() const { return uint64_t(chunkCount) * kChunkEntryBytes; }
  uint64_t fileBytes() const { return tableOffset + tableBytes(); }
};

// Writes the header into h[0..kStoreHeaderBytes), its checksum included.
void encodeHeader(const StoreHeader& header, uint8_t* h);
// The fields of a version-1 header whose prefix and checksum are already checked.
StoreHeader decodeHeader(const uint8_t* h);

// Where a chunk's arrays lie, relative to the chunk's start (patch_store.h).
struct ChunkLayout {
  uint64_t patches = 0, samples = 0, formFactorStarts = 0, senderStarts = 0;
  uint64_t formFactorColumns = 0, formFactorValues = 0, senderColumns = 0, senderValues = 0, bytes = 0;
};
ChunkLayout chunkLayout(uint32_t patchCount, uint32_t samplesPerPatch, uint64_t formFactorNonZeros,
                        uint64_t senderNonZeros);

void encodeChunkEntry(const StoreChunk& chunk, uint8_t* e);  // kChunkEntryBytes
StoreChunk decodeChunkEntry(const uint8_t* e);

// What differs between the parameters a store was made for and those asked for ("" if none):
// "made for 1024 rays per patch, 256 asked; ...".
std::string paramDifferences(const StoreParams& made, const StoreParams& asked);

}  // namespace bounce::local::detail
