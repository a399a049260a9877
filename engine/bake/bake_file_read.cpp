// Reading a bake file (bake_file.h): the header (Corrupt or Stale before anything else is
// read), the payload's checksum, then the payload, never trusted until checkBake() accepts it.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <system_error>

#include "engine/bake/bake_file.h"
#include "engine/bake/bake_file_bytes.h"
#include "engine/bake/bake_file_check.h"

namespace bounce::bake {
namespace {

namespace fs = std::filesystem;
using namespace detail;

// magic, version, header bytes, header checksum: the part every version shares.
constexpr size_t kPrefixBytes = 24;
constexpr uint32_t kMaxHeaderBytes = 4096;

// --- what differs (stale) -----------------------------------------------------------------------

std::string hexText(uint64_t v) {
  char text[32];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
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
  Reader(std::FILE* f, uint64_t payloadBytes) : file_(f), left_(payloadBytes) { buffer_.resize(kBakeChunk); }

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
    if (n >= kBakeChunk) {  // large arrays straight from the file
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
    const size_t n = size_t(std::min<uint64_t>(kBakeChunk, left_));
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

void getPatchSet(Reader& r, PatchSet& ps) {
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
}

void getFormFactors(Reader& r, SparseMatrix& F, FormFactorStats& st) {
  getSparse(r, F, "form-factor");
  st.rowSumMin = r.get<double>();
  st.rowSumMax = r.get<double>();
  st.rowSumMean = r.get<double>();
  st.reciprocityError = r.get<double>();
  st.rays = r.get<uint64_t>();
  st.seconds = r.get<double>();
}

// The compressed matrix, its alias tables and the dense matrix (one of the two is empty).
void getMatrices(Reader& r, Bake& b) {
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
}

void readPayload(Reader& r, Bake& b) {
  getPatchSet(r, b.patches);
  getFormFactors(r, b.formFactors, b.formFactorStats);
  getMatrices(r, b);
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

// --- the header -------------------------------------------------------------------------------

// Reads the header into `header` (kMaxHeaderBytes) and checks its checksum; returns its
// version. headerBytes: the size the header gives itself.
uint32_t readHeaderBytes(std::FILE* file, uint64_t size, uint8_t* header, uint32_t& headerBytes) {
  if (size == 0) throw CorruptFile("empty file");
  if (size < kPrefixBytes)
    throw CorruptFile("truncated inside the header (" + std::to_string(size) + " bytes)");
  if (std::fread(header, 1, kPrefixBytes, file) != kPrefixBytes) throw CorruptFile("read error in the header");
  if (std::memcmp(header, kBakeMagic, 8) != 0) throw CorruptFile("not a bounce bake file (no BOUNCEBK magic)");
  const uint32_t version = loadLittle<uint32_t>(header + 8);
  headerBytes = loadLittle<uint32_t>(header + 12);
  if (headerBytes < kPrefixBytes || headerBytes > kMaxHeaderBytes)
    throw CorruptFile("header size " + std::to_string(headerBytes));
  if (size < headerBytes)
    throw CorruptFile("truncated inside the header (" + std::to_string(size) + " of " + std::to_string(headerBytes) +
                      " bytes)");
  if (std::fread(header + kPrefixBytes, 1, headerBytes - kPrefixBytes, file) != headerBytes - kPrefixBytes)
    throw CorruptFile("read error in the header");
  const uint64_t headerSum = loadLittle<uint64_t>(header + kBakeHeaderChecksumOffset);
  storeLittle<uint64_t>(header + kBakeHeaderChecksumOffset, 0);
  if (bakeChecksum(header, headerBytes) != headerSum) throw CorruptFile("header checksum mismatch");
  return version;
}

// The fields of a version kBakeFileVersion header (bake_file.h).
struct Header {
  uint64_t sceneHash = 0, payloadBytes = 0, payloadSum = 0;
  BakeParams made;  // the parameters the bake was made for
};

// Throws CorruptFile for codes out of range. jobs (not stored) are those asked for.
Header parseHeader(const uint8_t* header, const BakeParams& asked) {
  Header h;
  h.sceneHash = loadLittle<uint64_t>(header + 24);
  BakeParams& made = h.made;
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
  made.compression = compression == 0   ? Compression::None
                     : compression == 1 ? Compression::Block8
                                        : Compression::Block16;
  made.dropBudget = loadLittle<float>(header + 80);
  if (!validDropBudget(made.dropBudget))
    throw CorruptFile("drop budget " + floatText(made.dropBudget));
  const uint32_t firstBounceWord = loadLittle<uint32_t>(header + 84);
  const uint32_t firstBounce = firstBounceWord & ~kSenderSamplesBit;
  if (firstBounce > uint32_t(FirstBounce::InMatrix))
    throw CorruptFile("first-bounce code " + std::to_string(firstBounceWord));
  made.firstBounce = FirstBounce(firstBounce);
  made.senderSamples = (firstBounceWord & kSenderSamplesBit) != 0;
  h.payloadBytes = loadLittle<uint64_t>(header + 64);
  h.payloadSum = loadLittle<uint64_t>(header + kBakePayloadChecksumOffset);
  return h;
}

// --- the payload ------------------------------------------------------------------------------

// Checksum first, then parse: a damaged file says so, instead of whatever its damage happens to
// break first. Leaves the file at the payload's start.
void checkPayloadChecksum(std::FILE* file, uint32_t headerBytes, const Header& h) {
  std::vector<uint8_t> chunk(kBakeChunk);
  Checksum sum;
  for (uint64_t left = h.payloadBytes; left > 0;) {
    const size_t n = size_t(std::min<uint64_t>(left, kBakeChunk));
    if (std::fread(chunk.data(), 1, n, file) != n) throw CorruptFile("read error in the payload");
    sum.update(chunk.data(), n);
    left -= n;
  }
  if (sum.finish() != h.payloadSum) throw CorruptFile("payload checksum mismatch: the file is damaged");
  if (std::fseek(file, long(headerBytes), SEEK_SET) != 0) throw CorruptFile("cannot seek to the payload");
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

  uint8_t header[kMaxHeaderBytes];
  uint32_t headerBytes = 0;
  const uint32_t version = readHeaderBytes(file.get(), size, header, headerBytes);
  if (version != kBakeFileVersion)
    return result(BakeFileState::Stale, name + ": stale (bake file format version " + std::to_string(version) +
                                            ", this build reads version " + std::to_string(kBakeFileVersion) + ")");
  if (headerBytes != kBakeHeaderBytes)
    throw CorruptFile("header of " + std::to_string(headerBytes) + " bytes, version " +
                      std::to_string(kBakeFileVersion) + " has " + std::to_string(kBakeHeaderBytes));
  const Header h = parseHeader(header, asked);
  if (h.payloadBytes > size - headerBytes)
    throw CorruptFile("truncated: " + std::to_string(size - headerBytes) + " of " + std::to_string(h.payloadBytes) +
                      " payload bytes present");
  if (h.payloadBytes < size - headerBytes)
    throw CorruptFile(std::to_string(size - headerBytes - h.payloadBytes) + " bytes after the payload");

  if (h.sceneHash != sceneHash)
    return result(BakeFileState::Stale, name + ": stale (made for another scene: hash " + hexText(h.sceneHash) +
                                            ", this scene " + hexText(sceneHash) + ")");
  if (std::string d = paramDifferences(h.made, asked); !d.empty())
    return result(BakeFileState::Stale, name + ": stale (" + d + ")");

  checkPayloadChecksum(file.get(), headerBytes, h);
  BakeFileResult r;
  r.bake.emplace();
  Bake& b = *r.bake;
  b.params = h.made;
  b.sceneHash = h.sceneHash;
  Reader reader(file.get(), h.payloadBytes);
  readPayload(reader, b);
  if (std::string problem = checkBake(b, /*otherMatrixEmpty=*/true); !problem.empty()) throw CorruptFile(problem);
  r.state = BakeFileState::Ok;
  return r;
}

}  // namespace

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
