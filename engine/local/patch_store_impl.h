#pragma once
// What an open PatchStore holds (private to engine/local; patch_store.h): the map, the checked
// header, table and resident section, and the once-per-chunk checks of the sections read lazily.
#include <atomic>
#include <bit>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/local/patch_store.h"
#include "engine/local/patch_store_format.h"

namespace bounce::local {

// Rows, samples and vertex weights are handed out as spans into the map: the file's
// little-endian words are the host's.
static_assert(std::endian::native == std::endian::little, "the patch store is read in place (little-endian hosts)");
static_assert(sizeof(bake::PatchSample) == kSampleBytes && alignof(bake::PatchSample) <= 4);
static_assert(sizeof(bake::VertexPatchWeights) == kVertexWeightBytes && alignof(bake::VertexPatchWeights) <= 4);

// A section checked once, on first access, by whichever thread gets there first; its result
// (good, or the problem) is kept, so a damaged section fails the same way every time.
struct LazyCheck {
  enum : uint8_t { kUnchecked, kGood, kBad };
  std::atomic<uint8_t> state{kUnchecked};
  std::mutex mutex;
  std::string problem;  // kBad: the full message

  // Runs check() (returning "" or the message) the first time; throws bounce::Error with the
  // message whenever the section is bad.
  template <class Check>
  void require(const Check& check) {
    if (state.load(std::memory_order_acquire) == kGood) return;
    std::lock_guard<std::mutex> lock(mutex);
    if (state.load(std::memory_order_relaxed) == kUnchecked) {
      problem = check();
      state.store(problem.empty() ? kGood : kBad, std::memory_order_release);
    }
    if (state.load(std::memory_order_relaxed) == kBad) throw Error(problem);
  }
};

struct PatchStore::Impl {
  std::filesystem::path path;
  std::string name;  // path.string(), the prefix of every message
  const uint8_t* map = nullptr;
  size_t mapBytes = 0;
  detail::StoreHeader header;
  std::vector<PatchSummary> summaries;
  std::vector<StoreChunk> chunks;
  std::vector<detail::ChunkLayout> layouts;  // per chunk
  std::unique_ptr<LazyCheck[]> chunkChecks;
  LazyCheck vertexCheck;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl();

  // "" or "<name>: chunk <c> (patches <a>..<b>): <problem>".
  std::string chunkProblem(uint32_t c) const;
  std::string vertexProblem() const;
  // Checks patch i's range and its chunk; returns the chunk.
  uint32_t requirePatch(uint32_t i) const;
  const uint8_t* chunkBytes(uint32_t c) const { return map + chunks[c].offset; }
};

}  // namespace bounce::local
