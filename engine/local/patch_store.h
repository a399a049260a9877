#pragma once
// The scene-wide patch store (`<scene>.bounce-store`): what the local matrix streams from, for
// one scene and one set of patch and ray parameters - every patch, its injection samples, its
// sparse form-factor row over all patches of the scene and its sender-sample row, and the
// render vertices' patch weights. store_bake.h writes one out of core; PatchStore reads it
// through a read-only memory map, checking each chunk of patches on first access, so a reader
// touches only the chunks it needs and one damaged chunk leaves the others readable.
//
// The byte layout (docs/local-store.md has it with the reasons). Little-endian; every section
// starts at a multiple of 8 bytes and the sections are contiguous, in this order:
//   header     kStoreHeaderBytes: magic "BOUNCEST", version, scene hash, parameters, counts,
//              the checksums of the resident section, the vertex section and the table, the
//              table's offset, and its own checksum (kStoreHeaderChecksumOffset)
//   resident   per patch (kResidentPatchBytes): centre, area, normal, albedo (10 f32)
//   vertices   per render vertex (kVertexWeightBytes): 4 u32 patches, 4 f32 weights
//   chunks     patches [c P, min((c + 1) P, N)) for P = patches per chunk (a power of two,
//              kStorePatchesPerChunk by default), each (n patches, S samples per patch, f and s
//              non-zeros of F and of the sender rows):
//                n x (emission 3 f32, material u32)   n S x (position 3 f32, normal 3 f32)
//                F row starts (n + 1) u32             sender row starts (n + 1) u32
//                F columns f u32, F values f f32      sender columns s u32, sender values s f32
//              row starts count from the chunk's first entry; columns ascend within a row
//   table      per chunk (kChunkEntryBytes): offset u64, bytes u64, checksum u64, F non-zeros
//              u64, sender non-zeros u64, first patch u32, patch count u32
// Checksums are bake::bakeChecksum (engine/bake/bake_file.h) of a section's bytes; the header's
// is computed with its own field read as zero. The file ends where the table ends.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include <glm/glm.hpp>

#include "engine/bake/patches.h"
#include "engine/bake/form_factors.h"
#include "engine/scene/scene.h"

namespace bounce::local {

// 1: the first version.
constexpr uint32_t kStoreVersion = 1;
constexpr uint32_t kStoreHeaderBytes = 128;
constexpr size_t kStoreHeaderChecksumOffset = 16;
// Patches per chunk that store_bake.h writes unless told otherwise: a chunk of Sponza's rows at
// 1024 rays is then 0.8-1.4 MB on average (at most 2.8 MB), checked in 0.3-0.7 ms, and 42k
// patches make 164 chunks (docs/local-store.md).
constexpr uint32_t kStorePatchesPerChunk = 256;
constexpr uint32_t kMaxStorePatchesPerChunk = 1u << 16;
constexpr uint64_t kResidentPatchBytes = 10 * 4;
constexpr uint64_t kVertexWeightBytes = 8 * 4;
constexpr uint64_t kChunkPatchBytes = 4 * 4;
constexpr uint64_t kSampleBytes = 6 * 4;
constexpr uint64_t kChunkEntryBytes = 5 * 8 + 2 * 4;

// The parameters a store is made for: its identity besides the scene (jobs is not part of it).
struct StoreParams {
  bake::PatchOptions patches;           // patchSize (0: from targetCount), targetCount, samplesPerPatch
  bake::FormFactorOptions formFactors;  // raysPerPatch, seed
};

// What the local set ranks every patch by: kept in memory for all patches (resident section).
struct PatchSummary {
  glm::vec3 centre{0};
  float area = 0;
  glm::vec3 normal{0, 1, 0};
  glm::vec3 albedo{0};
};

// One sparse row: columns ascending, values in (0, 1]. The spans point into the store's map and
// live as long as the PatchStore.
struct StoreRow {
  std::span<const uint32_t> columns;
  std::span<const float> values;
  size_t size() const { return columns.size(); }
};

struct StoreChunk {
  uint64_t offset = 0, bytes = 0, checksum = 0;
  uint64_t formFactorNonZeros = 0, senderNonZeros = 0;
  uint32_t firstPatch = 0, patchCount = 0;
};

enum class StoreState { Ok, Missing, Corrupt, Stale };

class PatchStore;

struct StoreOpenResult;

// An open store. Every accessor is safe to call from several threads at once. The accessors of
// one patch check its chunk on first access (checksum, row starts, columns in range and
// ascending, values finite): a damaged chunk throws bounce::Error "<path>: chunk <c> (patches
// <a>..<b>): <problem>" on this and every later access to it, while other chunks stay readable.
class PatchStore {
 public:
  // Opens `path` for this scene hash and these parameters. Checks the header, the chunk table
  // and the resident section at once; never throws for bad content. Missing: no such file;
  // Corrupt: not a store (magic), truncated or longer than its table says, a header, table or
  // resident checksum mismatch, a table entry out of range or inconsistent, absurd counts;
  // Stale: another format version, another scene or other parameters (naming what differs).
  static StoreOpenResult open(const std::filesystem::path& path, uint64_t sceneHash, const StoreParams& params);

  PatchStore(PatchStore&&) noexcept;
  PatchStore& operator=(PatchStore&&) noexcept;
  ~PatchStore();

  const std::filesystem::path& path() const;
  uint64_t sceneHash() const;
  const StoreParams& params() const;  // as the header gives them
  float patchSize() const;            // the patch size used (bake::PatchSet::patchSize)
  uint32_t patchCount() const;
  uint32_t samplesPerPatch() const;
  uint32_t patchesPerChunk() const;
  uint32_t chunkCount() const;
  uint32_t renderVertexCount() const;
  uint32_t renderTriangleCount() const;
  uint64_t formFactorNonZeros() const;  // all rows
  uint64_t senderNonZeros() const;
  uint64_t fileBytes() const;

  // Resident: every patch's centre, area, normal and albedo, checked at open; no chunk is read.
  std::span<const PatchSummary> summaries() const;
  const StoreChunk& chunk(uint32_t c) const;
  uint32_t chunkOf(uint32_t patch) const { return patch / patchesPerChunk(); }

  // The accessors of one patch (throw bounce::Error for a patch out of range or a damaged chunk).
  // patch(): firstTriangle and triangleCount are 0 (the store keeps no triangles).
  bake::Patch patch(uint32_t i) const;
  std::span<const bake::PatchSample> samples(uint32_t i) const;  // samplesPerPatch()
  StoreRow formFactorRow(uint32_t i) const;  // columns: patches
  StoreRow senderRow(uint32_t i) const;      // columns: patch * samplesPerPatch() + sample

  // Checks chunk c now (as a first access would); throws as the accessors do.
  void checkChunk(uint32_t c) const;
  // Every chunk and the vertex section; the first problem, "" if none. Never throws.
  std::string checkAll() const;

  // The render vertices' patch weights (checked on first access: checksum, patches in range,
  // weights finite); throws bounce::Error "<path>: vertex weights: <problem>".
  std::span<const bake::VertexPatchWeights> vertexWeights() const;
  // "" when `renderScene` is the mesh the store was made for (vertex and triangle count), else
  // what differs: a store of another build of the refinement (bake::renderSceneFor's check).
  std::string renderMeshMismatch(const scene::Scene& renderScene) const;
  // bake::refineScene(source, patchSize()); throws bounce::Error when it does not fit.
  scene::Scene renderSceneFor(const scene::Scene& source) const;
  // Every patch with its samples and the vertex weights, as the GI passes that light every
  // patch of the scene take them (gi inject, gi spread); no triangles. Reads every chunk.
  bake::PatchSet patchSet() const;

  struct Impl;

 private:
  explicit PatchStore(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct StoreOpenResult {
  StoreState state = StoreState::Missing;
  std::string message;  // "<path>: not found" | "<path>: corrupt (<problem>)" | "<path>: stale (<what differs>)"
  std::optional<PatchStore> store;  // state == Ok
};

}  // namespace bounce::local
