// Opening a patch store (patch_store.h): the file mapped read-only, then the header (Corrupt or
// Stale before anything else is trusted), the chunk table and the resident section, all
// checked before the store is handed out. Chunks and vertex weights wait for their first access
// (patch_store_read.cpp).
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "engine/bake/bake_file.h"
#include "engine/bake/bake_file_bytes.h"
#include "engine/local/patch_store_impl.h"

namespace bounce::local {
namespace {

namespace fs = std::filesystem;
using bake::detail::loadLittle;
using bake::detail::storeLittle;
using namespace detail;

struct CorruptStore : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct StaleStore : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string hexText(uint64_t v) {
  char text[32];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Maps the whole file read-only into impl.
void mapFile(PatchStore::Impl& impl) {
  const int fd = ::open(impl.name.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw CorruptStore(std::string("cannot open (") + std::strerror(errno) + ")");
  struct stat st = {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw CorruptStore(std::string("cannot read its size (") + std::strerror(err) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw CorruptStore("not a regular file");
  }
  impl.mapBytes = size_t(st.st_size);
  if (impl.mapBytes == 0) {
    ::close(fd);
    throw CorruptStore("empty file");
  }
  void* p = ::mmap(nullptr, impl.mapBytes, PROT_READ, MAP_SHARED, fd, 0);
  const int err = errno;
  ::close(fd);  // the map keeps the file
  if (p == MAP_FAILED) {
    impl.mapBytes = 0;
    throw CorruptStore(std::string("cannot map (") + std::strerror(err) + ")");
  }
  impl.map = static_cast<const uint8_t*>(p);
}

// The prefix, the header's checksum and its version; the version-1 fields into impl.header.
void readHeader(PatchStore::Impl& impl) {
  const size_t size = impl.mapBytes;
  if (size < kStorePrefixBytes) throw CorruptStore("truncated inside the header (" + std::to_string(size) + " bytes)");
  if (std::memcmp(impl.map, kStoreMagic, 8) != 0) throw CorruptStore("not a bounce patch store (no BOUNCEST magic)");
  const uint32_t version = loadLittle<uint32_t>(impl.map + 8);
  const uint32_t headerBytes = loadLittle<uint32_t>(impl.map + 12);
  if (headerBytes < kStorePrefixBytes || headerBytes > kMaxStoreHeaderBytes || headerBytes % 8 != 0)
    throw CorruptStore("header size " + std::to_string(headerBytes));
  if (size < headerBytes)
    throw CorruptStore("truncated inside the header (" + std::to_string(size) + " of " + std::to_string(headerBytes) +
                       " bytes)");
  uint8_t header[kMaxStoreHeaderBytes];
  std::memcpy(header, impl.map, headerBytes);
  const uint64_t sum = loadLittle<uint64_t>(header + kStoreHeaderChecksumOffset);
  storeLittle<uint64_t>(header + kStoreHeaderChecksumOffset, 0);
  if (bake::bakeChecksum(header, headerBytes) != sum) throw CorruptStore("header checksum mismatch");
  if (version != kStoreVersion)
    throw StaleStore("patch store format version " + std::to_string(version) + ", this build reads version " +
                     std::to_string(kStoreVersion));
  if (headerBytes != kStoreHeaderBytes)
    throw CorruptStore("header of " + std::to_string(headerBytes) + " bytes, version " +
                       std::to_string(kStoreVersion) + " has " + std::to_string(kStoreHeaderBytes));
  if (loadLittle<uint32_t>(header + 76) != 0) throw CorruptStore("reserved header word is not zero");
  impl.header = decodeHeader(header);
}

// The counts every later check relies on.
void checkCounts(const StoreHeader& h) {
  const uint32_t P = h.patchesPerChunk, S = h.params.patches.samplesPerPatch;
  if (P == 0 || P > kMaxStorePatchesPerChunk || (P & (P - 1)) != 0)
    throw CorruptStore(std::to_string(P) + " patches per chunk (a power of two up to " +
                       std::to_string(kMaxStorePatchesPerChunk) + " expected)");
  if (S == 0 || S > 64) throw CorruptStore(std::to_string(S) + " samples per patch");
  if (h.params.formFactors.raysPerPatch == 0) throw CorruptStore("0 rays per patch");
  if (h.patchCount == 0) throw CorruptStore("no patches");
  if (uint64_t(h.patchCount) * S > 0x7fffffffu) throw CorruptStore(std::to_string(h.patchCount) + " patches");
  const uint32_t chunks = uint32_t((uint64_t(h.patchCount) + P - 1) / P);
  if (h.chunkCount != chunks)
    throw CorruptStore(std::to_string(h.chunkCount) + " chunks for " + std::to_string(h.patchCount) +
                       " patches of " + std::to_string(P) + " per chunk (" + std::to_string(chunks) + " expected)");
  if (!(std::isfinite(h.patchSize) && h.patchSize > 0)) throw CorruptStore("patch size " + std::to_string(h.patchSize));
  if (h.renderVertices == 0 || h.renderTriangles == 0) throw CorruptStore("no render mesh");
}

// The table's entries: the chunks tile the file between the vertex section and the table, in
// order, each of the size its counts give, their non-zeros adding up to the header's.
void readTable(PatchStore::Impl& impl) {
  const StoreHeader& h = impl.header;
  const uint64_t size = impl.mapBytes;
  if (h.tableOffset < h.firstChunkOffset())
    throw CorruptStore("chunk table at byte " + std::to_string(h.tableOffset) + ", inside the sections before it (" +
                       std::to_string(h.firstChunkOffset()) + " bytes)");
  const uint64_t promised = h.fileBytes();  // overflows only in a forged header, caught below
  if (h.tableOffset > size || h.tableBytes() > size - h.tableOffset)
    throw CorruptStore("truncated (" + std::to_string(size) + " of " + std::to_string(promised) + " bytes)");
  if (size != promised) throw CorruptStore(std::to_string(size - promised) + " bytes after the chunk table");
  const uint8_t* table = impl.map + h.tableOffset;
  if (bake::bakeChecksum(table, h.tableBytes()) != h.tableChecksum) throw CorruptStore("chunk table checksum mismatch");
  const uint32_t P = h.patchesPerChunk, S = h.params.patches.samplesPerPatch;
  const uint64_t R = h.params.formFactors.raysPerPatch;
  uint64_t at = h.firstChunkOffset(), f = 0, s = 0;
  impl.chunks.resize(h.chunkCount);
  impl.layouts.resize(h.chunkCount);
  for (uint32_t c = 0; c < h.chunkCount; ++c) {
    const StoreChunk e = decodeChunkEntry(table + uint64_t(c) * kChunkEntryBytes);
    const std::string entry = "chunk table entry " + std::to_string(c) + ": ";
    const uint32_t first = c * P, n = std::min(P, h.patchCount - first);
    if (e.firstPatch != first || e.patchCount != n)
      throw CorruptStore(entry + "patches " + std::to_string(e.firstPatch) + "+" + std::to_string(e.patchCount) +
                         ", expected " + std::to_string(first) + "+" + std::to_string(n));
    if (e.formFactorNonZeros > n * R || e.senderNonZeros > n * R)
      throw CorruptStore(entry + "more non-zeros than " + std::to_string(n) + " rows of " + std::to_string(R) +
                         " rays hold");
    const ChunkLayout layout = chunkLayout(n, S, e.formFactorNonZeros, e.senderNonZeros);
    if (e.offset != at || e.bytes != layout.bytes || e.bytes > h.tableOffset - at)
      throw CorruptStore(entry + "bytes " + std::to_string(e.offset) + "+" + std::to_string(e.bytes) +
                         " out of range (expected " + std::to_string(at) + "+" + std::to_string(layout.bytes) +
                         ", before the table at " + std::to_string(h.tableOffset) + ")");
    at += e.bytes;
    f += e.formFactorNonZeros;
    s += e.senderNonZeros;
    impl.chunks[c] = e;
    impl.layouts[c] = layout;
  }
  if (at != h.tableOffset)
    throw CorruptStore(std::to_string(h.tableOffset - at) + " bytes between the last chunk and the table");
  if (f != h.formFactorNonZeros || s != h.senderNonZeros)
    throw CorruptStore("the chunks hold " + std::to_string(f) + " and " + std::to_string(s) +
                       " non-zeros, the header says " + std::to_string(h.formFactorNonZeros) + " and " +
                       std::to_string(h.senderNonZeros));
}

void readResident(PatchStore::Impl& impl) {
  const StoreHeader& h = impl.header;
  const uint8_t* p = impl.map + h.residentOffset();
  if (bake::bakeChecksum(p, h.residentBytes()) != h.residentChecksum)
    throw CorruptStore("resident section checksum mismatch");
  impl.summaries.resize(h.patchCount);
  for (uint32_t i = 0; i < h.patchCount; ++i, p += kResidentPatchBytes) {
    PatchSummary& s = impl.summaries[i];
    float v[10];
    for (int k = 0; k < 10; ++k) v[k] = loadLittle<float>(p + 4 * k);
    s.centre = {v[0], v[1], v[2]};
    s.area = v[3];
    s.normal = {v[4], v[5], v[6]};
    s.albedo = {v[7], v[8], v[9]};
    const float length = glm::length(s.normal);
    if (!(finite(s.centre) && std::isfinite(s.area) && s.area > 0 && std::fabs(length - 1) < 1e-3f &&
          glm::all(glm::greaterThanEqual(s.albedo, glm::vec3(0))) && glm::all(glm::lessThanEqual(s.albedo, glm::vec3(1)))))
      throw CorruptStore("resident patch " + std::to_string(i) + " has an invalid centre, area, normal or albedo");
  }
  impl.chunkChecks = std::make_unique<LazyCheck[]>(h.chunkCount);
}

StoreOpenResult result(StoreState state, std::string message) {
  StoreOpenResult r;
  r.state = state;
  r.message = std::move(message);
  return r;
}

}  // namespace

PatchStore::Impl::~Impl() {
  if (map) ::munmap(const_cast<uint8_t*>(map), mapBytes);
}

StoreOpenResult PatchStore::open(const fs::path& path, uint64_t sceneHash, const StoreParams& asked) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->name = path.string();
  const std::string& name = impl->name;
  std::error_code ec;
  if (!fs::exists(fs::status(path, ec))) return result(StoreState::Missing, name + ": not found");
  try {
    mapFile(*impl);
    readHeader(*impl);
    const StoreHeader& h = impl->header;
    if (h.sceneHash != sceneHash)
      throw StaleStore("made for another scene: hash " + hexText(h.sceneHash) + ", this scene " + hexText(sceneHash));
    if (std::string d = paramDifferences(h.params, asked); !d.empty()) throw StaleStore(d);
    checkCounts(h);
    readTable(*impl);
    readResident(*impl);
  } catch (const StaleStore& e) {
    return result(StoreState::Stale, name + ": stale (" + e.what() + ")");
  } catch (const CorruptStore& e) {
    return result(StoreState::Corrupt, name + ": corrupt (" + e.what() + ")");
  }
  StoreOpenResult r = result(StoreState::Ok, "");
  r.store.emplace(PatchStore(std::move(impl)));
  return r;
}

PatchStore::PatchStore(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PatchStore::PatchStore(PatchStore&&) noexcept = default;
PatchStore& PatchStore::operator=(PatchStore&&) noexcept = default;
PatchStore::~PatchStore() = default;

}  // namespace bounce::local
