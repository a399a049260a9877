// Writing a patch store chunk by chunk (store_bake_write.h).
#include "engine/local/store_bake_write.h"

#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <span>

#include "engine/bake/bake_file.h"
#include "engine/error.h"

namespace bounce::local::detail {

namespace fs = std::filesystem;

// The sections are the host's words copied as they are (the reader maps them in place).
static_assert(std::endian::native == std::endian::little, "the patch store is written in place (little-endian hosts)");

namespace {

template <class T>
uint8_t* append(uint8_t* p, const T* data, size_t count) {
  if (count) std::memcpy(p, data, count * sizeof(T));
  return p + count * sizeof(T);
}

// A chunk's row starts, relative to its first entry (u32: a chunk holds at most 2^16 rows of
// at most 2^20 entries).
uint8_t* appendStarts(uint8_t* p, const bake::SparseMatrix& m) {
  for (uint64_t s : m.rowStart) {
    const uint32_t v = uint32_t(s - m.rowStart[0]);
    p = append(p, &v, 1);
  }
  return p;
}

}  // namespace

StoreWriter::StoreWriter(const fs::path& path, const StoreHeader& header, const bake::PatchSet& ps)
    : path_(path), temp_(path.string() + ".tmp"), name_(path.string()), header_(header) {
  file_ = std::fopen(temp_.c_str(), "wb");
  if (!file_) throw Error(name_ + ": cannot create " + temp_.string() + " (" + std::strerror(errno) + ")");
  const uint8_t zeros[kStoreHeaderBytes] = {};
  write(zeros, sizeof zeros);  // the header comes last, when its checksums are known

  std::vector<float> resident;
  resident.reserve(ps.size() * 10);
  for (const bake::Patch& p : ps.patches)
    for (float v : {p.centre.x, p.centre.y, p.centre.z, p.area, p.normal.x, p.normal.y, p.normal.z, p.albedo.x,
                    p.albedo.y, p.albedo.z})
      resident.push_back(v);
  header_.residentChecksum = bake::bakeChecksum(resident.data(), resident.size() * sizeof(float));
  write(resident.data(), resident.size() * sizeof(float));
  const size_t vertexBytes = ps.vertexWeights.size() * sizeof(bake::VertexPatchWeights);
  header_.vertexChecksum = bake::bakeChecksum(ps.vertexWeights.data(), vertexBytes);
  write(ps.vertexWeights.data(), vertexBytes);
}

StoreWriter::~StoreWriter() {
  if (file_) {
    std::fclose(file_);
    std::error_code ignored;
    fs::remove(temp_, ignored);
  }
}

void StoreWriter::write(const void* data, size_t bytes) {
  if (bytes && std::fwrite(data, 1, bytes, file_) != bytes)
    throw Error(name_ + ": cannot write " + temp_.string() + " (" + std::strerror(errno) + ")");
  offset_ += bytes;
}

void StoreWriter::writeChunk(uint32_t first, const bake::PatchSet& ps, const ChunkRows& rows) {
  const uint32_t n = rows.sender.rows, S = ps.samplesPerPatch;
  StoreChunk c;
  c.offset = offset_;
  c.firstPatch = first;
  c.patchCount = n;
  c.formFactorNonZeros = rows.formFactors.nonZeros();
  c.senderNonZeros = rows.sender.nonZeros();
  const ChunkLayout l = chunkLayout(n, S, c.formFactorNonZeros, c.senderNonZeros);
  c.bytes = l.bytes;
  buffer_.assign(l.bytes, 0);
  uint8_t* p = buffer_.data();
  for (uint32_t i = first; i < first + n; ++i) {
    const bake::Patch& patch = ps.patches[i];
    p = append(p, &patch.emission.x, 3);
    p = append(p, &patch.material, 1);
  }
  for (const bake::PatchSample& s : std::span(ps.samples).subspan(size_t(first) * S, size_t(n) * S)) {
    p = append(p, &s.position.x, 3);
    p = append(p, &s.normal.x, 3);
  }
  p = appendStarts(p, rows.formFactors);
  p = appendStarts(p, rows.sender);
  p = append(p, rows.formFactors.column.data(), rows.formFactors.column.size());
  p = append(p, rows.formFactors.value.data(), rows.formFactors.value.size());
  p = append(p, rows.sender.column.data(), rows.sender.column.size());
  p = append(p, rows.sender.value.data(), rows.sender.value.size());
  if (p != buffer_.data() + l.bytes) throw Error(name_ + ": chunk layout mismatch while writing");  // a bug here
  c.checksum = bake::bakeChecksum(buffer_.data(), buffer_.size());
  write(buffer_.data(), buffer_.size());
  chunks_.push_back(c);
  header_.formFactorNonZeros += c.formFactorNonZeros;
  header_.senderNonZeros += c.senderNonZeros;
}

uint64_t StoreWriter::finish() {
  if (chunks_.size() != header_.chunkCount)
    throw Error(name_ + ": " + std::to_string(chunks_.size()) + " of " + std::to_string(header_.chunkCount) +
                " chunks written");
  header_.tableOffset = offset_;
  std::vector<uint8_t> table(chunks_.size() * kChunkEntryBytes);
  for (size_t c = 0; c < chunks_.size(); ++c) encodeChunkEntry(chunks_[c], table.data() + c * kChunkEntryBytes);
  header_.tableChecksum = bake::bakeChecksum(table.data(), table.size());
  write(table.data(), table.size());
  uint8_t header[kStoreHeaderBytes];
  encodeHeader(header_, header);
  const bool ok = std::fseek(file_, 0, SEEK_SET) == 0 && std::fwrite(header, 1, sizeof header, file_) == sizeof header &&
                  std::fflush(file_) == 0 && ::fsync(fileno(file_)) == 0;
  const int err = errno;
  const int closed = std::fclose(file_);
  file_ = nullptr;
  std::error_code ec;
  if (!ok || closed != 0) {
    fs::remove(temp_, ec);
    throw Error(name_ + ": cannot write " + temp_.string() + " (" + std::strerror(ok ? errno : err) + ")");
  }
  fs::rename(temp_, path_, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp_, ignored);
    throw Error(name_ + ": cannot rename " + temp_.string() + " to it (" + ec.message() + ")");
  }
  return offset_;
}

}  // namespace bounce::local::detail
