#pragma once
// The bake file: versioned little-endian binary.
//   header: magic "BOUNCEBK", format version, scene hash, the BakeParams, payload size and a
//           64-bit checksum of the payload
//   payload: the Bake's sections (patches, samples, vertex weights, form factors, matrix),
//           each with its element count
// Written to a temporary file and renamed, so an interrupted write never leaves a broken
// file. Reading checks everything; a file that does not fit is reported, never trusted.
#include <filesystem>
#include <optional>
#include <string>

#include "engine/bake/bake.h"

namespace bounce::bake {

constexpr uint32_t kBakeFileVersion = 1;

// Throws bounce::Error naming the path on I/O failure.
void writeBakeFile(const std::filesystem::path& path, const Bake& bake);

enum class BakeFileState { Ok, Missing, Corrupt, Stale };

struct BakeFileResult {
  BakeFileState state = BakeFileState::Missing;
  std::string message;  // "<path>: <why>" unless Ok
  std::optional<Bake> bake;
};

// Reads a bake made for this scene hash and these parameters (jobs ignored). Never throws for
// bad content: Missing, Corrupt (magic, version of another build, truncation, checksum,
// inconsistent sizes) or Stale (another scene or other parameters) with a message.
BakeFileResult readBakeFile(const std::filesystem::path& path, uint64_t sceneHash, const BakeParams& params);

}  // namespace bounce::bake
