#pragma once
// The bake file: versioned little-endian binary.
//   header: magic "BOUNCEBK", format version, scene hash, the BakeParams, payload size and a
//           64-bit checksum of the payload
//   payload: the Bake's sections (patches, samples, vertex weights, form factors, matrix,
//           alias tables, vertex gather), each with its element count; a compressed bake's alias tables
//           may be absent (an empty section: the GI builds them when it needs them)
// Written to a temporary file and renamed, so an interrupted write never leaves a broken
// file. Reading checks everything; a file that does not fit is reported, never trusted.
//
// Header layout (byte offsets). The first 24 bytes keep their meaning in every version, so
// any build can tell a damaged header (Corrupt) from one of another version (Stale):
//    0  char[8] "BOUNCEBK"
//    8  u32     format version (kBakeFileVersion)
//   12  u32     header bytes (kBakeHeaderBytes in version 1)
//   16  u64     bakeChecksum() of the header bytes with this field read as zero
//   -- version 1 --
//   24  u64     scene hash
//   32  f32     PatchOptions::patchSize      36  u32  PatchOptions::targetCount
//   40  u32     PatchOptions::samplesPerPatch
//   44  u32     FormFactorOptions::raysPerPatch  48  u32  FormFactorOptions::seed
//   52  i32     bounces (kInfiniteBounces = -1)  56  u32  compression (0 none, 1 block8, 2 block16)
//   60  u32     VertexGatherOptions::rays (0: none; version 7)
//   64  u64     payload bytes (the file is exactly header + payload bytes)
//   72  u64     bakeChecksum() of the payload
//   80  f32     BakeParams::dropBudget (version 8)
//   84  u32     BakeParams::firstBounce (0 auto, 1 separate, 2 in the matrix; version 9), plus
//               kSenderSamplesBit where BakeParams::senderSamples (version 11)
// Payload: every array is a u64 element count followed by its elements; the order is that
// of the Bake's fields (see bake_file_write.cpp, writePayload()). docs/bake-format.md describes the
// format and its versions.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "engine/bake/bake.h"

namespace bounce::bake {

// 2: block offsets and colour factors; 3: offsets times t; 4: alias tables (temporal
// radiosity); 5, 6: alias-table weights from the codes and block maps only (cheaper sampling);
// 7: the vertex gather (rays in the header, its sparse rows after the dense matrix);
// 8: block dropping (the drop budget in the header) and exact row sums;
// 9: the first bounce outside the matrix (its mode in the header, the matrix's flag after its
// global scale); 10: a chroma byte per block row in every block; 11: the sender-sample form
// factors (their flag in the header, their sparse rows after the vertex gather's)
constexpr uint32_t kBakeFileVersion = 11;
constexpr uint32_t kSenderSamplesBit = 0x100;
constexpr uint32_t kBakeHeaderBytes = 88;
constexpr size_t kBakeHeaderChecksumOffset = 16;
constexpr size_t kBakePayloadChecksumOffset = 72;

// Throws bounce::Error naming the path on I/O failure (and leaves neither the file nor its
// temporary behind; an existing file at `path` is replaced only by a complete new one).
void writeBakeFile(const std::filesystem::path& path, const Bake& bake);

enum class BakeFileState { Ok, Missing, Corrupt, Stale };

struct BakeFileResult {
  BakeFileState state = BakeFileState::Missing;
  std::string message;  // "<path>: <why>" unless Ok
  std::optional<Bake> bake;
};

// Reads a bake made for this scene hash and these parameters (jobs ignored). Never throws for
// bad content: Missing, Corrupt (magic, truncation, checksum, inconsistent sizes or values)
// or Stale (another format version, another scene or other parameters) with a message.
// Messages: "<path>: not found", "<path>: corrupt (<problem>)", "<path>: stale (<what differs>)".
BakeFileResult readBakeFile(const std::filesystem::path& path, uint64_t sceneHash, const BakeParams& params);

// The file's 64-bit checksum: four interleaved FNV-1a-style lanes over 8-byte little-endian
// words (bijective per word, so any change of one word changes it), a byte-wise tail, the
// length, and a final mix. About memory speed (a 200 MB matrix adds a few tens of ms).
uint64_t bakeChecksum(const void* data, size_t bytes);

}  // namespace bounce::bake
