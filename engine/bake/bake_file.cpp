#include "engine/bake/bake_file.h"

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>
#include <type_traits>

#include "engine/error.h"

namespace bounce::bake {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'B', 'O', 'U', 'N', 'C', 'E', 'B', 'K'};
// magic, version, header bytes, header checksum: the part every version shares.
constexpr size_t kPrefixBytes = 24;
constexpr uint32_t kMaxHeaderBytes = 4096;
constexpr size_t kChunk = size_t(1) << 20;
constexpr size_t kMaxStageName = 256;

// Sizes in the file of the composite elements (field by field, no padding).
constexpr uint64_t kPatchBytes = 16 * 4;
constexpr uint64_t kSampleBytes = 6 * 4;
constexpr uint64_t kVertexWeightBytes = 8 * 4;
constexpr uint64_t kMinStageBytes = 4 + 8;

constexpr bool kLittle = std::endian::native == std::endian::little;

template <class T>
T byteSwap(T v) {
  static_assert(std::is_trivially_copyable_v<T> && (sizeof(T) == 1 || sizeof(T) == 4 || sizeof(T) == 8));
  if constexpr (sizeof(T) == 4) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    u = __builtin_bswap32(u);
    std::memcpy(&v, &u, 4);
  } else if constexpr (sizeof(T) == 8) {
    uint64_t u;
    std::memcpy(&u, &v, 8);
    u = __builtin_bswap64(u);
    std::memcpy(&v, &u, 8);
  }
  return v;
}

template <class T>
T fromLittle(T v) {
  if constexpr (kLittle) return v;
  else return byteSwap(v);
}

template <class T>
T loadLittle(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return fromLittle(v);
}

template <class T>
void storeLittle(uint8_t* p, T v) {
  v = fromLittle(v);  // the swap is its own inverse
  std::memcpy(p, &v, sizeof(T));
}

// --- checksum -------------------------------------------------------------------------------

constexpr uint64_t kFnvOffset = 0xcbf29ce484222325ull;
constexpr uint64_t kFnvPrime = 0x100000001b3ull;
// The word lanes multiply by an odd constant with many set bits (FNV's prime has few, which
// mixes 8-byte words poorly); the xor-shift spreads high bits down. Both steps are bijective.
constexpr uint64_t kWordPrime = 0x9e3779b97f4a7c15ull;

class Checksum {
 public:
  Checksum() {
    for (int i = 0; i < 4; ++i) lane_[i] = kFnvOffset + uint64_t(i) * kWordPrime;
  }

  void update(const void* data, size_t n) {
    if (n == 0) return;
    auto* p = static_cast<const uint8_t*>(data);
    length_ += n;
    if (pendingBytes_ > 0) {
      const size_t take = std::min(32 - pendingBytes_, n);
      std::memcpy(pending_ + pendingBytes_, p, take);
      pendingBytes_ += take;
      p += take;
      n -= take;
      if (pendingBytes_ < 32) return;
      block(pending_);
      pendingBytes_ = 0;
    }
    for (; n >= 32; p += 32, n -= 32) block(p);
    std::memcpy(pending_, p, n);
    pendingBytes_ = n;
  }

  uint64_t finish() const {
    uint64_t lane[4] = {lane_[0], lane_[1], lane_[2], lane_[3]};
    for (size_t i = 0; i < pendingBytes_; ++i) lane[0] = (lane[0] ^ pending_[i]) * kFnvPrime;
    uint64_t r = (kFnvOffset ^ length_) * kFnvPrime;
    for (uint64_t h : lane) {
      r = (r ^ h) * kWordPrime;
      r ^= r >> 29;
    }
    // murmur3's 64-bit finaliser
    r ^= r >> 33;
    r *= 0xff51afd7ed558ccdull;
    r ^= r >> 33;
    r *= 0xc4ceb9fe1a85ec53ull;
    r ^= r >> 33;
    return r;
  }

 private:
  void block(const uint8_t* p) {
    for (int i = 0; i < 4; ++i) {
      const uint64_t h = (lane_[i] ^ loadLittle<uint64_t>(p + 8 * i)) * kWordPrime;
      lane_[i] = h ^ (h >> 32);
    }
  }

  uint64_t lane_[4];
  uint8_t pending_[32] = {};
  size_t pendingBytes_ = 0;
  uint64_t length_ = 0;
};

// --- names used in messages -----------------------------------------------------------------

std::string floatText(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

std::string hexText(uint64_t v) {
  char text[32];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
}

// Kept here rather than calling compressionName()/bouncesName() so the file format has no
// link-time dependency on the stages (and its names cannot drift with theirs).
const char* compressionText(Compression c) {
  switch (c) {
    case Compression::None: return "none";
    case Compression::Block8: return "block8";
    case Compression::Block16: return "block16";
  }
  return "?";
}

uint32_t compressionCode(Compression c) {
  switch (c) {
    case Compression::None: return 0;
    case Compression::Block8: return 1;
    case Compression::Block16: return 2;
  }
  return 0xffffffffu;
}

std::string bouncesText(int bounces) {
  return bounces == kInfiniteBounces ? "inf" : std::to_string(bounces);
}

std::string patchRequestText(const PatchOptions& o) {
  return o.patchSize != 0 ? "patch size " + floatText(o.patchSize) : std::to_string(o.targetCount) + " patches";
}

// What differs between the parameters a bake was made for and those asked for ("" if none).
std::string paramDifferences(const BakeParams& made, const BakeParams& asked) {
  std::string out;
  auto differ = [&](const std::string& was, const std::string& now) {
    if (!out.empty()) out += "; ";
    out += "made for " + was + ", " + now + " asked";
  };
  const PatchOptions &m = made.patches, &a = asked.patches;
  const bool sameSize = std::memcmp(&m.patchSize, &a.patchSize, sizeof(float)) == 0;
  if (!sameSize || (m.patchSize == 0 && m.targetCount != a.targetCount)) {
    // "made for 1024 patches, 4096 asked"; the unit is repeated only when the kinds differ.
    const bool sameKind = (m.patchSize == 0) == (a.patchSize == 0);
    differ(patchRequestText(m), !sameKind ? patchRequestText(a)
                                : a.patchSize == 0 ? std::to_string(a.targetCount) : floatText(a.patchSize));
  }
  if (m.samplesPerPatch != a.samplesPerPatch)
    differ(std::to_string(m.samplesPerPatch) + " samples per patch", std::to_string(a.samplesPerPatch));
  if (made.formFactors.raysPerPatch != asked.formFactors.raysPerPatch)
    differ(std::to_string(made.formFactors.raysPerPatch) + " rays per patch",
           std::to_string(asked.formFactors.raysPerPatch));
  if (made.formFactors.seed != asked.formFactors.seed)
    differ("seed " + std::to_string(made.formFactors.seed), std::to_string(asked.formFactors.seed));
  if (made.bounces != asked.bounces) differ(bouncesText(made.bounces) + " bounces", bouncesText(asked.bounces));
  if (made.vertexGather.rays != asked.vertexGather.rays)
    differ(std::to_string(made.vertexGather.rays) + " vertex-gather rays", std::to_string(asked.vertexGather.rays));
  if (made.compression != asked.compression)
    differ(std::string("compression ") + compressionText(made.compression), compressionText(asked.compression));
  if (made.compression != Compression::None && std::memcmp(&made.dropBudget, &asked.dropBudget, sizeof(float)) != 0)
    differ("drop budget " + floatText(made.dropBudget), floatText(asked.dropBudget));
  if (made.compression != Compression::None && made.firstBounce != asked.firstBounce)
    differ("first bounce " + firstBounceName(made.firstBounce), firstBounceName(asked.firstBounce));
  if (made.compression != Compression::None && made.senderSamples != asked.senderSamples)
    differ(std::string("sender samples ") + (made.senderSamples ? "on" : "off"), asked.senderSamples ? "on" : "off");
  return out;
}

// --- consistency ----------------------------------------------------------------------------

bool finite(float v) { return std::isfinite(v); }
bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finiteHalf(uint32_t bits16) { return ((bits16 >> 10) & 0x1f) != 0x1f; }

template <class Index>
std::string checkOffsets(const std::vector<Index>& start, uint64_t expectedSize, uint64_t end, const char* what) {
  if (start.size() != expectedSize)
    return std::string(what) + " has " + std::to_string(start.size()) + " entries, expected " +
           std::to_string(expectedSize);
  if (start.front() != 0) return std::string(what) + "[0] is " + std::to_string(start.front()) + ", not 0";
  for (size_t i = 1; i < start.size(); ++i)
    if (start[i] < start[i - 1]) return std::string(what) + " decreases at " + std::to_string(i);
  if (start.back() != end)
    return std::string(what) + " ends at " + std::to_string(start.back()) + ", the data has " + std::to_string(end);
  return "";
}

// The problem with a bake ("" if none): everything the GI passes index or multiply must be in
// range and finite. Only the matrix the compression calls for is checked (and must exist).
std::string checkBake(const Bake& b, bool otherMatrixEmpty) {
  const PatchSet& ps = b.patches;
  const uint64_t n = ps.patches.size();
  if (n == 0) return "no patches";
  if (n > 0xffffffffull) return "too many patches";
  if (!(finite(ps.patchSize) && ps.patchSize > 0)) return "patch size " + floatText(ps.patchSize);
  const uint64_t triangles = ps.trianglePatch.size();
  for (uint64_t i = 0; i < n; ++i) {
    const Patch& p = ps.patches[i];
    if (!(finite(p.centre) && finite(p.normal) && finite(p.albedo) && finite(p.emission) && finite(p.area)))
      return "patch " + std::to_string(i) + " has a non-finite value";
    if (!(p.area > 0)) return "patch " + std::to_string(i) + " has area " + floatText(p.area);
    if (uint64_t(p.firstTriangle) + p.triangleCount > ps.triangles.size())
      return "patch " + std::to_string(i) + " triangles " + std::to_string(p.firstTriangle) + "+" +
             std::to_string(p.triangleCount) + " exceed the " + std::to_string(ps.triangles.size()) + " listed";
  }
  for (size_t k = 0; k < ps.triangles.size(); ++k)
    if (ps.triangles[k] >= triangles)
      return "patch triangle " + std::to_string(k) + " is render triangle " + std::to_string(ps.triangles[k]) +
             " of " + std::to_string(triangles);
  for (size_t t = 0; t < ps.trianglePatch.size(); ++t)
    if (ps.trianglePatch[t] >= n)
      return "render triangle " + std::to_string(t) + " belongs to patch " + std::to_string(ps.trianglePatch[t]) +
             " of " + std::to_string(n);
  if (ps.samples.size() != uint64_t(ps.samplesPerPatch) * n)
    return std::to_string(ps.samples.size()) + " samples for " + std::to_string(n) + " patches of " +
           std::to_string(ps.samplesPerPatch);
  for (size_t s = 0; s < ps.samples.size(); ++s)
    if (!(finite(ps.samples[s].position) && finite(ps.samples[s].normal)))
      return "sample " + std::to_string(s) + " has a non-finite value";
  for (size_t v = 0; v < ps.vertexWeights.size(); ++v)
    for (int k = 0; k < 4; ++k) {
      const VertexPatchWeights& w = ps.vertexWeights[v];
      if (w.patch[k] >= n)
        return "vertex " + std::to_string(v) + " weights patch " + std::to_string(w.patch[k]) + " of " +
               std::to_string(n);
      if (!(finite(w.weight[k]) && w.weight[k] >= 0))
        return "vertex " + std::to_string(v) + " has weight " + floatText(w.weight[k]);
    }

  const SparseMatrix& F = b.formFactors;
  if (F.rows != n || F.cols != n)
    return "form factors are " + std::to_string(F.rows) + "x" + std::to_string(F.cols) + " for " +
           std::to_string(n) + " patches";
  if (F.value.size() != F.column.size())
    return "form factors have " + std::to_string(F.value.size()) + " values and " +
           std::to_string(F.column.size()) + " columns";
  if (std::string e = checkOffsets(F.rowStart, n + 1, F.column.size(), "form-factor rowStart"); !e.empty()) return e;
  for (uint64_t r = 0; r < n; ++r)
    for (uint64_t k = F.rowStart[r]; k < F.rowStart[r + 1]; ++k) {
      if (F.column[k] >= n || (k > F.rowStart[r] && F.column[k] <= F.column[k - 1]))
        return "form-factor row " + std::to_string(r) + " has column " + std::to_string(F.column[k]) +
               " out of range or order";
      if (!finite(F.value[k])) return "form-factor row " + std::to_string(r) + " has a non-finite value";
    }
  const FormFactorStats& st = b.formFactorStats;
  for (double v : {st.rowSumMin, st.rowSumMax, st.rowSumMean, st.reciprocityError, st.seconds})
    if (!std::isfinite(v)) return "form-factor statistics are not finite";

  const CompressedMatrix& M = b.matrix;
  const DenseRGB& D = b.dense;
  if (b.params.compression == Compression::None) {
    if (D.n != n) return "dense matrix is for " + std::to_string(D.n) + " patches, not " + std::to_string(n);
    for (int c = 0; c < 3; ++c) {
      if (D.channel[c].size() != n * n)
        return "dense matrix channel " + std::to_string(c) + " has " + std::to_string(D.channel[c].size()) +
               " entries, expected " + std::to_string(n * n);
      if (!std::all_of(D.channel[c].begin(), D.channel[c].end(), [](float v) { return std::isfinite(v); }))
        return "dense matrix channel " + std::to_string(c) + " has a non-finite value";
    }
    if (otherMatrixEmpty && (M.n != 0 || !M.blockRowStart.empty() || !M.blockColumn.empty() || !M.blockData.empty() ||
                             !M.rowColour.empty() || !M.columnColour.empty()))
      return "a compressed matrix in an uncompressed bake";
    if (otherMatrixEmpty && (b.aliasTables.n != 0 || !b.aliasTables.rowWeight.empty() || !b.aliasTables.entries.empty()))
      return "alias tables in an uncompressed bake";
  } else {
    const uint32_t B = b.params.compression == Compression::Block8 ? 8 : 16;
    if (M.n != n) return "compressed matrix is for " + std::to_string(M.n) + " patches, not " + std::to_string(n);
    if (M.blockSize != B)
      return "block size " + std::to_string(M.blockSize) + " for compression " + compressionText(b.params.compression);
    if (M.blockRows != (n + B - 1) / B)
      return std::to_string(M.blockRows) + " block rows for " + std::to_string(n) + " patches";
    if (!(finite(M.globalScale) && M.globalScale >= 0)) return "global scale " + floatText(M.globalScale);
    if (M.firstBounceSeparate && b.params.firstBounce == FirstBounce::InMatrix)
      return "a first bounce outside the matrix that its parameters keep inside";
    if (!M.firstBounceSeparate && b.params.firstBounce == FirstBounce::Separate)
      return "a first bounce inside the matrix that its parameters keep outside";
    if (std::string e = checkOffsets(M.blockRowStart, uint64_t(M.blockRows) + 1, M.blockColumn.size(), "blockRowStart");
        !e.empty())
      return e;
    for (size_t k = 0; k < M.blockColumn.size(); ++k)
      if (M.blockColumn[k] >= M.blockRows)
        return "block " + std::to_string(k) + " has column " + std::to_string(M.blockColumn[k]) + " of " +
               std::to_string(M.blockRows);
    if (M.blockData.size() != M.blockCount() * M.wordsPerBlock())
      return "block data has " + std::to_string(M.blockData.size()) + " words for " + std::to_string(M.blockCount()) +
             " blocks of " + std::to_string(M.wordsPerBlock());
    for (uint64_t k = 0; k < M.blockCount(); ++k) {
      const uint32_t w0 = M.blockData[k * M.wordsPerBlock()], w1 = M.blockData[k * M.wordsPerBlock() + 1],
                     w2 = M.blockData[k * M.wordsPerBlock() + 2];
      if (!(finiteHalf(w0 & 0xffff) && finiteHalf(w0 >> 16) && finiteHalf(w1 & 0xffff) && finiteHalf(w1 >> 16) &&
            finiteHalf(w2 & 0xffff) && finiteHalf(w2 >> 16)))
        return "block " + std::to_string(k) + " has a non-finite scale or offset";
    }
    if (M.rowColour.size() != size_t(n) * 4 || M.columnColour.size() != size_t(n) * 4)
      return "colour factors for " + std::to_string(M.rowColour.size() / 4) + " rows and " +
             std::to_string(M.columnColour.size() / 4) + " columns, not " + std::to_string(n);
    for (const std::vector<float>* f : {&M.rowColour, &M.columnColour})
      if (!std::all_of(f->begin(), f->end(), [](float v) { return std::isfinite(v) && v >= 0; }))
        return "a colour factor is negative or not finite";
    if (otherMatrixEmpty && (D.n != 0 || !D.channel[0].empty() || !D.channel[1].empty() || !D.channel[2].empty()))
      return "a dense matrix in a compressed bake";
    const RowAliasTables& T = b.aliasTables;
    if (!(T.n == 0 && T.rowWeight.empty() && T.entries.empty()))
      if (std::string e = checkRowAliasTables(T, M); !e.empty()) return e;
  }
  // Sender samples: exactly where the first bounce is outside the matrix and they are asked
  // for; patches x (patch, sample) columns whose sums per patch are F's entries.
  const SparseMatrix& Fs = b.senderFormFactors;
  const bool wantsSenders = b.params.compression != Compression::None && M.firstBounceSeparate && b.params.senderSamples;
  if (!wantsSenders) {
    if (Fs.rows != 0 || Fs.cols != 0 || !Fs.rowStart.empty() || !Fs.column.empty() || !Fs.value.empty())
      return "sender-sample form factors in a bake that does not use them";
  } else {
    const uint64_t S = ps.samplesPerPatch;
    if (Fs.rows != n || Fs.cols != n * S)
      return "sender-sample form factors are " + std::to_string(Fs.rows) + "x" + std::to_string(Fs.cols) + " for " +
             std::to_string(n) + " patches of " + std::to_string(S) + " samples";
    if (Fs.value.size() != Fs.column.size()) return "sender-sample values and columns differ in number";
    if (std::string e = checkOffsets(Fs.rowStart, uint64_t(n) + 1, Fs.column.size(), "sender-sample rowStart"); !e.empty())
      return e;
    const SparseMatrix& F = b.formFactors;
    if (F.rowStart.size() != n + 1 || F.column.size() != F.value.size() || F.rowStart.back() != F.column.size())
      return "sender-sample form factors without consistent form factors";
    for (uint64_t r = 0; r < n; ++r) {
      uint64_t f = F.rowStart[r];
      for (uint64_t k = Fs.rowStart[r]; k < Fs.rowStart[r + 1];) {
        const uint32_t j = Fs.column[k] / uint32_t(S);
        double sum = 0;
        for (; k < Fs.rowStart[r + 1] && Fs.column[k] / S == j; ++k) {
          if (!(finite(Fs.value[k]) && Fs.value[k] > 0) || (k > Fs.rowStart[r] && Fs.column[k] <= Fs.column[k - 1]))
            return "sender-sample row " + std::to_string(r) + " has an entry out of order or not positive";
          sum += Fs.value[k];
        }
        while (f < F.rowStart[r + 1] && F.column[f] < j) ++f;
        if (f >= F.rowStart[r + 1] || F.column[f] != j || std::abs(sum - F.value[f]) > 1e-5 * F.value[f] + 1e-9)
          return "sender-sample row " + std::to_string(r) + " does not add up to F's entry of patch " + std::to_string(j);
      }
    }
  }
  const SparseMatrix& G = b.vertexGather;
  if (b.params.vertexGather.rays == 0) {
    if (G.rows != 0 || G.cols != 0 || !G.rowStart.empty() || !G.column.empty() || !G.value.empty())
      return "a vertex gather in a bake made without one";
  } else {
    const uint64_t V = ps.vertexWeights.size();
    if (G.rows != V || G.cols != n)
      return "vertex gather is " + std::to_string(G.rows) + "x" + std::to_string(G.cols) + " for " + std::to_string(V) +
             " vertices and " + std::to_string(n) + " patches";
    if (G.value.size() != G.column.size()) return "vertex gather values and columns differ in number";
    if (std::string e = checkOffsets(G.rowStart, V + 1, G.column.size(), "vertex-gather rowStart"); !e.empty()) return e;
    const float R = float(b.params.vertexGather.rays);
    for (uint64_t r = 0; r < V; ++r)
      for (uint64_t k = G.rowStart[r]; k < G.rowStart[r + 1]; ++k) {
        if (G.column[k] >= n || (k > G.rowStart[r] && G.column[k] <= G.column[k - 1]))
          return "vertex-gather row " + std::to_string(r) + " has column " + std::to_string(G.column[k]) +
                 " out of range or order";
        // Counts of rays: the GPU stores them in 8 bits.
        const float count = G.value[k] * R;
        if (!(finite(G.value[k]) && count >= 0.5f && count <= R + 0.5f && std::abs(count - std::round(count)) < 1e-3f))
          return "vertex-gather row " + std::to_string(r) + " has value " + floatText(G.value[k]) + ", not a ray count / " +
                 std::to_string(b.params.vertexGather.rays);
      }
  }
  for (const auto& [name, seconds] : b.stageSeconds) {
    if (name.size() > kMaxStageName) return "stage name of " + std::to_string(name.size()) + " bytes";
    if (!(std::isfinite(seconds) && seconds >= 0)) return "stage '" + name + "' took " + floatText(seconds) + " s";
  }
  return "";
}

// --- writing --------------------------------------------------------------------------------

class Writer {
 public:
  Writer(std::FILE* f, const std::string& name) : file_(f), name_(name) { buffer_.reserve(kChunk + 64); }

  template <class T>
  void put(T v) {
    static_assert(std::is_arithmetic_v<T>);
    const size_t at = buffer_.size();
    buffer_.resize(at + sizeof(T));
    storeLittle(buffer_.data() + at, v);
    if (buffer_.size() >= kChunk) flush();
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

void writePayload(Writer& w, const Bake& b) {
  const PatchSet& ps = b.patches;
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

  putSparse(w, b.formFactors);
  const FormFactorStats& st = b.formFactorStats;
  w.put(st.rowSumMin);
  w.put(st.rowSumMax);
  w.put(st.rowSumMean);
  w.put(st.reciprocityError);
  w.put(st.rays);
  w.put(st.seconds);

  // Only the matrix the compression calls for; the other section is written empty.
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
  std::memcpy(h, kMagic, 8);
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

// --- reading --------------------------------------------------------------------------------

struct CorruptFile : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// Reads the payload, never past its end: every count is checked against the bytes left
// before anything is allocated for it.
class Reader {
 public:
  Reader(std::FILE* f, uint64_t payloadBytes) : file_(f), left_(payloadBytes) { buffer_.resize(kChunk); }

  uint64_t left() const { return left_ + (end_ - pos_); }

  void read(void* out, size_t n) {
    if (n > left()) throw CorruptFile("truncated payload");
    if (n == 0) return;  // (an empty vector's data() may be null)
    auto* dst = static_cast<uint8_t*>(out);
    const size_t buffered = std::min(n, end_ - pos_);
    std::memcpy(dst, buffer_.data() + pos_, buffered);
    pos_ += buffered;
    dst += buffered;
    n -= buffered;
    if (n >= kChunk) {  // large arrays straight from the file
      fill(dst, n);
      return;
    }
    if (n > 0) {
      refill();
      std::memcpy(dst, buffer_.data(), n);
      pos_ = n;
    }
  }

  template <class T>
  T get() {
    static_assert(std::is_arithmetic_v<T>);
    if (end_ - pos_ >= sizeof(T)) {
      const T v = loadLittle<T>(buffer_.data() + pos_);
      pos_ += sizeof(T);
      return v;
    }
    uint8_t bytes[sizeof(T)];
    read(bytes, sizeof(T));
    return loadLittle<T>(bytes);
  }
  glm::vec3 getVec3() {
    const float x = get<float>(), y = get<float>(), z = get<float>();
    return {x, y, z};
  }

  // An element count that must fit in what is left of the payload.
  uint64_t count(uint64_t elementBytes, const char* what) {
    const uint64_t c = get<uint64_t>();
    if (c > left() / elementBytes)
      throw CorruptFile(std::string(what) + ": " + std::to_string(c) + " elements of " + std::to_string(elementBytes) +
                        " bytes do not fit in the " + std::to_string(left()) + " payload bytes left");
    return c;
  }

  template <class T>
  void getArray(std::vector<T>& v, const char* what) {
    v.resize(count(sizeof(T), what));
    read(v.data(), v.size() * sizeof(T));
    if constexpr (!kLittle)
      for (T& x : v) x = byteSwap(x);
  }

  std::string getString(const char* what) {
    const uint32_t length = get<uint32_t>();
    if (length > kMaxStageName || length > left())
      throw CorruptFile(std::string(what) + ": a name of " + std::to_string(length) + " bytes");
    std::string s(length, '\0');
    read(s.data(), length);
    return s;
  }

 private:
  void fill(uint8_t* dst, size_t n) {
    if (std::fread(dst, 1, n, file_) != n) throw CorruptFile("read error or truncated payload");
    left_ -= n;
  }
  void refill() {
    const size_t n = size_t(std::min<uint64_t>(kChunk, left_));
    fill(buffer_.data(), n);
    pos_ = 0;
    end_ = n;
  }

  std::FILE* file_;
  uint64_t left_;  // in the file, beyond the buffer
  std::vector<uint8_t> buffer_;
  size_t pos_ = 0, end_ = 0;
};

void getSparse(Reader& r, SparseMatrix& m, const std::string& what) {
  m.rows = r.get<uint32_t>();
  m.cols = r.get<uint32_t>();
  r.getArray(m.rowStart, (what + " row starts").c_str());
  r.getArray(m.column, (what + " columns").c_str());
  r.getArray(m.value, (what + " values").c_str());
}

void readPayload(Reader& r, Bake& b) {
  PatchSet& ps = b.patches;
  ps.patchSize = r.get<float>();
  ps.patches.resize(r.count(kPatchBytes, "patches"));
  for (Patch& p : ps.patches) {
    p.centre = r.getVec3();
    p.area = r.get<float>();
    p.normal = r.getVec3();
    p.material = r.get<uint32_t>();
    p.albedo = r.getVec3();
    p.firstTriangle = r.get<uint32_t>();
    p.emission = r.getVec3();
    p.triangleCount = r.get<uint32_t>();
  }
  r.getArray(ps.triangles, "patch triangles");
  r.getArray(ps.trianglePatch, "triangle patches");
  ps.samplesPerPatch = r.get<uint32_t>();
  ps.samples.resize(r.count(kSampleBytes, "samples"));
  for (PatchSample& s : ps.samples) {
    s.position = r.getVec3();
    s.normal = r.getVec3();
  }
  ps.vertexWeights.resize(r.count(kVertexWeightBytes, "vertex weights"));
  for (VertexPatchWeights& v : ps.vertexWeights) {
    for (uint32_t& p : v.patch) p = r.get<uint32_t>();
    for (float& x : v.weight) x = r.get<float>();
  }

  getSparse(r, b.formFactors, "form-factor");
  FormFactorStats& st = b.formFactorStats;
  st.rowSumMin = r.get<double>();
  st.rowSumMax = r.get<double>();
  st.rowSumMean = r.get<double>();
  st.reciprocityError = r.get<double>();
  st.rays = r.get<uint64_t>();
  st.seconds = r.get<double>();

  CompressedMatrix& M = b.matrix;
  M.n = r.get<uint32_t>();
  M.blockSize = r.get<uint32_t>();
  M.blockRows = r.get<uint32_t>();
  M.globalScale = r.get<float>();
  const uint32_t separate = r.get<uint32_t>();
  if (separate > 1) throw CorruptFile("first-bounce flag " + std::to_string(separate));
  M.firstBounceSeparate = separate == 1;
  r.getArray(M.blockRowStart, "block row starts");
  r.getArray(M.blockColumn, "block columns");
  r.getArray(M.blockData, "block data");
  r.getArray(M.rowColour, "row colours");
  r.getArray(M.columnColour, "column colours");
  RowAliasTables& T = b.aliasTables;
  T.n = r.get<uint32_t>();
  T.blockSize = r.get<uint32_t>();
  r.getArray(T.rowWeight, "alias-table row weights");
  r.getArray(T.entries, "alias-table entries");
  DenseRGB& D = b.dense;
  D.n = r.get<uint32_t>();
  for (auto& c : D.channel) r.getArray(c, "dense matrix");
  getSparse(r, b.vertexGather, "vertex-gather");
  getSparse(r, b.senderFormFactors, "sender-sample");

  b.stageSeconds.resize(r.count(kMinStageBytes, "stage times"));
  for (auto& [name, seconds] : b.stageSeconds) {
    name = r.getString("stage times");
    seconds = r.get<double>();
  }
  if (r.left() != 0) throw CorruptFile(std::to_string(r.left()) + " bytes after the last section");
}

BakeFileResult result(BakeFileState state, std::string message) {
  BakeFileResult r;
  r.state = state;
  r.message = std::move(message);
  return r;
}

BakeFileResult readChecked(const fs::path& path, uint64_t sceneHash, const BakeParams& asked) {
  const std::string name = path.string();
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) return result(BakeFileState::Missing, name + ": not found");
  if (fs::is_directory(status)) throw CorruptFile("a directory, not a bake file");
  const uint64_t size = fs::file_size(path, ec);
  if (ec) throw CorruptFile("cannot read its size (" + ec.message() + ")");
  File file(std::fopen(name.c_str(), "rb"));
  if (!file) throw CorruptFile(std::string("cannot open (") + std::strerror(errno) + ")");
  if (size == 0) throw CorruptFile("empty file");
  if (size < kPrefixBytes)
    throw CorruptFile("truncated inside the header (" + std::to_string(size) + " bytes)");

  uint8_t header[kMaxHeaderBytes];
  if (std::fread(header, 1, kPrefixBytes, file.get()) != kPrefixBytes) throw CorruptFile("read error in the header");
  if (std::memcmp(header, kMagic, 8) != 0) throw CorruptFile("not a bounce bake file (no BOUNCEBK magic)");
  const uint32_t version = loadLittle<uint32_t>(header + 8);
  const uint32_t headerBytes = loadLittle<uint32_t>(header + 12);
  if (headerBytes < kPrefixBytes || headerBytes > kMaxHeaderBytes)
    throw CorruptFile("header size " + std::to_string(headerBytes));
  if (size < headerBytes)
    throw CorruptFile("truncated inside the header (" + std::to_string(size) + " of " + std::to_string(headerBytes) +
                      " bytes)");
  if (std::fread(header + kPrefixBytes, 1, headerBytes - kPrefixBytes, file.get()) != headerBytes - kPrefixBytes)
    throw CorruptFile("read error in the header");
  const uint64_t headerSum = loadLittle<uint64_t>(header + kBakeHeaderChecksumOffset);
  storeLittle<uint64_t>(header + kBakeHeaderChecksumOffset, 0);
  if (bakeChecksum(header, headerBytes) != headerSum) throw CorruptFile("header checksum mismatch");
  if (version != kBakeFileVersion)
    return result(BakeFileState::Stale, name + ": stale (bake file format version " + std::to_string(version) +
                                            ", this build reads version " + std::to_string(kBakeFileVersion) + ")");
  if (headerBytes != kBakeHeaderBytes)
    throw CorruptFile("header of " + std::to_string(headerBytes) + " bytes, version " +
                      std::to_string(kBakeFileVersion) + " has " + std::to_string(kBakeHeaderBytes));

  const uint64_t fileSceneHash = loadLittle<uint64_t>(header + 24);
  BakeParams made;
  made.patches.patchSize = loadLittle<float>(header + 32);
  made.patches.targetCount = loadLittle<uint32_t>(header + 36);
  made.patches.samplesPerPatch = loadLittle<uint32_t>(header + 40);
  made.formFactors.raysPerPatch = loadLittle<uint32_t>(header + 44);
  made.formFactors.seed = loadLittle<uint32_t>(header + 48);
  made.formFactors.jobs = asked.formFactors.jobs;
  made.bounces = loadLittle<int32_t>(header + 52);
  const uint32_t compression = loadLittle<uint32_t>(header + 56);
  if (compression > 2) throw CorruptFile("compression code " + std::to_string(compression));
  made.vertexGather.rays = loadLittle<uint32_t>(header + 60);
  if (made.vertexGather.rays != 0 &&
      (made.vertexGather.rays < kMinVertexGatherRays || made.vertexGather.rays > kMaxVertexGatherRays))
    throw CorruptFile("vertex-gather rays " + std::to_string(made.vertexGather.rays));
  made.vertexGather.seed = made.formFactors.seed;
  made.compression = compression == 0 ? Compression::None : compression == 1 ? Compression::Block8 : Compression::Block16;
  made.dropBudget = loadLittle<float>(header + 80);
  if (!validDropBudget(made.dropBudget))
    throw CorruptFile("drop budget " + floatText(made.dropBudget));
  const uint32_t firstBounceWord = loadLittle<uint32_t>(header + 84), firstBounce = firstBounceWord & ~kSenderSamplesBit;
  if (firstBounce > uint32_t(FirstBounce::InMatrix)) throw CorruptFile("first-bounce code " + std::to_string(firstBounceWord));
  made.firstBounce = FirstBounce(firstBounce);
  made.senderSamples = (firstBounceWord & kSenderSamplesBit) != 0;
  const uint64_t payloadBytes = loadLittle<uint64_t>(header + 64);
  const uint64_t payloadSum = loadLittle<uint64_t>(header + kBakePayloadChecksumOffset);
  if (payloadBytes > size - headerBytes)
    throw CorruptFile("truncated: " + std::to_string(size - headerBytes) + " of " + std::to_string(payloadBytes) +
                      " payload bytes present");
  if (payloadBytes < size - headerBytes)
    throw CorruptFile(std::to_string(size - headerBytes - payloadBytes) + " bytes after the payload");

  if (fileSceneHash != sceneHash)
    return result(BakeFileState::Stale, name + ": stale (made for another scene: hash " + hexText(fileSceneHash) +
                                            ", this scene " + hexText(sceneHash) + ")");
  if (std::string d = paramDifferences(made, asked); !d.empty())
    return result(BakeFileState::Stale, name + ": stale (" + d + ")");

  // Checksum first, then parse: a damaged file says so, instead of whatever its damage
  // happens to break first.
  {
    std::vector<uint8_t> chunk(kChunk);
    Checksum sum;
    for (uint64_t left = payloadBytes; left > 0;) {
      const size_t n = size_t(std::min<uint64_t>(left, kChunk));
      if (std::fread(chunk.data(), 1, n, file.get()) != n) throw CorruptFile("read error in the payload");
      sum.update(chunk.data(), n);
      left -= n;
    }
    if (sum.finish() != payloadSum) throw CorruptFile("payload checksum mismatch: the file is damaged");
  }
  if (std::fseek(file.get(), long(headerBytes), SEEK_SET) != 0) throw CorruptFile("cannot seek to the payload");

  BakeFileResult r;
  r.bake.emplace();
  Bake& b = *r.bake;
  b.params = made;
  b.sceneHash = fileSceneHash;
  Reader reader(file.get(), payloadBytes);
  readPayload(reader, b);
  if (std::string problem = checkBake(b, /*otherMatrixEmpty=*/true); !problem.empty()) throw CorruptFile(problem);
  r.state = BakeFileState::Ok;
  return r;
}

}  // namespace

uint64_t bakeChecksum(const void* data, size_t bytes) {
  Checksum sum;
  sum.update(data, bytes);
  return sum.finish();
}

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

BakeFileResult readBakeFile(const fs::path& path, uint64_t sceneHash, const BakeParams& params) {
  try {
    return readChecked(path, sceneHash, params);
  } catch (const CorruptFile& e) {
    return result(BakeFileState::Corrupt, path.string() + ": corrupt (" + e.what() + ")");
  } catch (const std::bad_alloc&) {
    return result(BakeFileState::Corrupt, path.string() + ": corrupt (too large to read into memory)");
  } catch (const std::length_error&) {
    return result(BakeFileState::Corrupt, path.string() + ": corrupt (a section too large to read)");
  }
}

}  // namespace bounce::bake
