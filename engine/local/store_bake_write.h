#pragma once
// Writing a patch store as its bake goes (private to engine/local; store_bake.h): the resident
// and vertex sections first, then one chunk at a time, then the table and the header, all into
// `<path>.tmp`, renamed over `path` by finish(). An unfinished writer removes its temporary.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/bake/patches.h"
#include "engine/local/patch_store_format.h"
#include "engine/local/store_bake_rows.h"

namespace bounce::local::detail {

class StoreWriter {
 public:
  // `header` carries the identity and the counts (scene hash, parameters, patches per chunk,
  // patch and chunk counts, patch size, render mesh); the writer fills in the rest. Throws
  // bounce::Error naming the path when the temporary file cannot be written.
  StoreWriter(const std::filesystem::path& path, const StoreHeader& header, const bake::PatchSet& patches);
  ~StoreWriter();
  StoreWriter(const StoreWriter&) = delete;
  StoreWriter& operator=(const StoreWriter&) = delete;

  // The next chunk: patches first .. first + rows' row count - 1 (chunks come in order).
  void writeChunk(uint32_t first, const bake::PatchSet& patches, const ChunkRows& rows);
  // Writes the table and the header, syncs, closes and renames; returns the file's bytes.
  uint64_t finish();

 private:
  void write(const void* data, size_t bytes);

  std::filesystem::path path_, temp_;
  std::string name_;
  std::FILE* file_ = nullptr;
  StoreHeader header_;
  std::vector<StoreChunk> chunks_;
  std::vector<uint8_t> buffer_;  // one chunk's bytes
  uint64_t offset_ = 0;
};

}  // namespace bounce::local::detail
