// Writing a bake file (bake_file.h): the payload through a checksumming buffer, then the
// header, into a temporary file renamed over the target.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "engine/bake/bake_file.h"
#include "engine/bake/bake_file_bytes.h"
#include "engine/bake/bake_file_check.h"
#include "engine/error.h"

namespace bounce::bake {
namespace {

namespace fs = std::filesystem;
using namespace detail;

uint32_t compressionCode(Compression c) {
  switch (c) {
    case Compression::None: return 0;
    case Compression::Block8: return 1;
    case Compression::Block16: return 2;
  }
  return 0xffffffffu;
}

class Writer {
 public:
  Writer(std::FILE* f, const std::string& name) : file_(f), name_(name) { buffer_.reserve(kBakeChunk + 64); }

  template <class T>
  void put(T v) {
    static_assert(std::is_arithmetic_v<T>);
    const size_t at = buffer_.size();
    buffer_.resize(at + sizeof(T));
    storeLittle(buffer_.data() + at, v);
    if (buffer_.size() >= kBakeChunk) flush();
  }
  void put(const glm::vec3& v) {
    put(v.x);
    put(v.y);
    put(v.z);
  }

  template <class T>
  void putArray(const std::vector<T>& v) {
    put<uint64_t>(v.size());
    if constexpr (kLittle) {
      flush();
      write(v.data(), v.size() * sizeof(T));
    } else {
      for (const T& x : v) put(x);
    }
  }

  void putString(const std::string& s) {
    put<uint32_t>(uint32_t(s.size()));
    flush();
    write(s.data(), s.size());
  }

  void flush() {
    write(buffer_.data(), buffer_.size());
    buffer_.clear();
  }

  uint64_t bytes() const { return bytes_; }
  uint64_t checksum() const { return sum_.finish(); }

 private:
  void write(const void* p, size_t n) {
    if (n == 0) return;
    if (std::fwrite(p, 1, n, file_) != n) throw Error(name_ + ": cannot write (" + std::strerror(errno) + ")");
    sum_.update(p, n);
    bytes_ += n;
  }

  std::FILE* file_;
  std::string name_;
  std::vector<uint8_t> buffer_;
  Checksum sum_;
  uint64_t bytes_ = 0;
};

void putSparse(Writer& w, const SparseMatrix& m) {
  w.put(m.rows);
  w.put(m.cols);
  w.putArray(m.rowStart);
  w.putArray(m.column);
  w.putArray(m.value);
}

// The payload's sections, in the order of the Bake's fields (bake_file.h).
void putPatchSet(Writer& w, const PatchSet& ps) {
  w.put(ps.patchSize);
  w.put<uint64_t>(ps.patches.size());
  for (const Patch& p : ps.patches) {
    w.put(p.centre);
    w.put(p.area);
    w.put(p.normal);
    w.put(p.material);
    w.put(p.albedo);
    w.put(p.firstTriangle);
    w.put(p.emission);
    w.put(p.triangleCount);
  }
  w.putArray(ps.triangles);
  w.putArray(ps.trianglePatch);
  w.put(ps.samplesPerPatch);
  w.put<uint64_t>(ps.samples.size());
  for (const PatchSample& s : ps.samples) {
    w.put(s.position);
    w.put(s.normal);
  }
  w.put<uint64_t>(ps.vertexWeights.size());
  for (const VertexPatchWeights& v : ps.vertexWeights) {
    for (uint32_t p : v.patch) w.put(p);
    for (float x : v.weight) w.put(x);
  }
}

void putFormFactors(Writer& w, const SparseMatrix& F, const FormFactorStats& st) {
  putSparse(w, F);
  w.put(st.rowSumMin);
  w.put(st.rowSumMax);
  w.put(st.rowSumMean);
  w.put(st.reciprocityError);
  w.put(st.rays);
  w.put(st.seconds);
}

// Only the matrix the compression calls for; the other section is written empty.
void putMatrices(Writer& w, const Bake& b) {
  const bool compressed = b.params.compression != Compression::None;
  const CompressedMatrix empty;
  const CompressedMatrix& M = compressed ? b.matrix : empty;
  w.put(M.n);
  w.put(M.blockSize);
  w.put(M.blockRows);
  w.put(M.globalScale);
  w.put(uint32_t(M.firstBounceSeparate ? 1 : 0));
  w.putArray(M.blockRowStart);
  w.putArray(M.blockColumn);
  w.putArray(M.blockData);
  w.putArray(M.rowColour);
  w.putArray(M.columnColour);
  const RowAliasTables noTables;
  const RowAliasTables& T = compressed ? b.aliasTables : noTables;
  w.put(T.n);
  w.put(T.blockSize);
  w.putArray(T.rowWeight);
  w.putArray(T.entries);
  const DenseRGB noDense;
  const DenseRGB& D = compressed ? noDense : b.dense;
  w.put(D.n);
  for (const auto& c : D.channel) w.putArray(c);
}

void writePayload(Writer& w, const Bake& b) {
  putPatchSet(w, b.patches);
  putFormFactors(w, b.formFactors, b.formFactorStats);
  putMatrices(w, b);
  putSparse(w, b.vertexGather);
  putSparse(w, b.senderFormFactors);
  w.put<uint64_t>(b.stageSeconds.size());
  for (const auto& [name, seconds] : b.stageSeconds) {
    w.putString(name);
    w.put(seconds);
  }
  w.flush();
}

void fillHeader(uint8_t* h, uint64_t sceneHash, const BakeParams& p, uint64_t payloadBytes, uint64_t payloadSum) {
  std::memset(h, 0, kBakeHeaderBytes);
  std::memcpy(h, kBakeMagic, 8);
  storeLittle<uint32_t>(h + 8, kBakeFileVersion);
  storeLittle<uint32_t>(h + 12, kBakeHeaderBytes);
  storeLittle<uint64_t>(h + 24, sceneHash);
  storeLittle<float>(h + 32, p.patches.patchSize);
  storeLittle<uint32_t>(h + 36, p.patches.targetCount);
  storeLittle<uint32_t>(h + 40, p.patches.samplesPerPatch);
  storeLittle<uint32_t>(h + 44, p.formFactors.raysPerPatch);
  storeLittle<uint32_t>(h + 48, p.formFactors.seed);
  storeLittle<int32_t>(h + 52, p.bounces);
  storeLittle<uint32_t>(h + 56, compressionCode(p.compression));
  storeLittle<uint32_t>(h + 60, p.vertexGather.rays);
  storeLittle<uint64_t>(h + 64, payloadBytes);
  storeLittle<float>(h + 80, p.dropBudget);
  storeLittle<uint32_t>(h + 84, uint32_t(p.firstBounce) | (p.senderSamples ? kSenderSamplesBit : 0u));
  storeLittle<uint64_t>(h + kBakePayloadChecksumOffset, payloadSum);
  storeLittle<uint64_t>(h + kBakeHeaderChecksumOffset, bakeChecksum(h, kBakeHeaderBytes));
}


}  // namespace

void writeBakeFile(const fs::path& path, const Bake& bake) {
  const std::string name = path.string();
  if (std::string problem = checkBake(bake, /*otherMatrixEmpty=*/false); !problem.empty())
    throw Error(name + ": refusing to write an inconsistent bake (" + problem + ")");
  const fs::path temp = name + ".tmp";
  std::FILE* f = std::fopen(temp.c_str(), "wb");
  if (!f) throw Error(name + ": cannot create " + temp.string() + " (" + std::strerror(errno) + ")");
  try {
    uint8_t header[kBakeHeaderBytes] = {};
    if (std::fwrite(header, 1, sizeof header, f) != sizeof header)
      throw Error(name + ": cannot write (" + std::strerror(errno) + ")");
    Writer w(f, name);
    writePayload(w, bake);
    fillHeader(header, bake.sceneHash, bake.params, w.bytes(), w.checksum());
    if (std::fseek(f, 0, SEEK_SET) != 0 || std::fwrite(header, 1, sizeof header, f) != sizeof header ||
        std::fflush(f) != 0 || ::fsync(fileno(f)) != 0)
      throw Error(name + ": cannot write (" + std::strerror(errno) + ")");
    const int closed = std::fclose(f);
    f = nullptr;
    if (closed != 0) throw Error(name + ": cannot write (" + std::strerror(errno) + ")");
    std::error_code ec;
    fs::rename(temp, path, ec);
    if (ec) throw Error(name + ": cannot rename " + temp.string() + " to it (" + ec.message() + ")");
  } catch (...) {
    if (f) std::fclose(f);
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw;
  }
}

}  // namespace bounce::bake
