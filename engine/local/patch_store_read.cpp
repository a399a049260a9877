// Reading an open patch store (patch_store.h): per patch its record, samples and rows, in place
// in the map, after its chunk's check on first access; the vertex weights likewise; the render
// mesh's fit.
#include <cmath>
#include <cstring>

#include "engine/bake/bake_file.h"
#include "engine/bake/refine.h"
#include "engine/error.h"
#include "engine/local/patch_store_impl.h"

namespace bounce::local {
namespace {

using namespace detail;

bool finite(const float* v, size_t n) {
  for (size_t k = 0; k < n; ++k)
    if (!std::isfinite(v[k])) return false;
  return true;
}

template <class T>
const T* at(const uint8_t* base, uint64_t offset) {
  return reinterpret_cast<const T*>(base + offset);
}

// The problem with one kind of rows of a chunk ("" if none): starts from 0 to `nonZeros`, never
// decreasing; columns ascending within a row and below `columns`; values in (0, 1].
std::string rowsProblem(const char* what, uint32_t n, const uint32_t* starts, const uint32_t* column,
                        const float* value, uint64_t nonZeros, uint64_t columns) {
  if (starts[0] != 0 || starts[n] != nonZeros)
    return std::string(what) + " row starts run from " + std::to_string(starts[0]) + " to " +
           std::to_string(starts[n]) + ", not 0 to " + std::to_string(nonZeros);
  for (uint32_t r = 0; r < n; ++r)  // all of them first: then no row reaches past the chunk's entries
    if (starts[r] > starts[r + 1]) return std::string(what) + " row starts decrease at row " + std::to_string(r);
  for (uint32_t r = 0; r < n; ++r) {
    for (uint32_t k = starts[r]; k < starts[r + 1]; ++k) {
      if (column[k] >= columns || (k > starts[r] && column[k] <= column[k - 1]))
        return std::string(what) + " row " + std::to_string(r) + " has column " + std::to_string(column[k]) +
               " out of order or range (" + std::to_string(columns) + " columns)";
      if (!(value[k] > 0 && value[k] <= 1))
        return std::string(what) + " row " + std::to_string(r) + " has value " + std::to_string(value[k]);
    }
  }
  return "";
}

}  // namespace

std::string PatchStore::Impl::chunkProblem(uint32_t c) const {
  const StoreChunk& e = chunks[c];
  const ChunkLayout& l = layouts[c];
  const uint8_t* p = chunkBytes(c);
  const std::string where = name + ": chunk " + std::to_string(c) + " (patches " + std::to_string(e.firstPatch) +
                            ".." + std::to_string(e.firstPatch + e.patchCount - 1) + "): ";
  const uint64_t sum = bake::bakeChecksum(p, e.bytes);
  if (sum != e.checksum) return where + "checksum mismatch: the chunk is damaged";
  const uint32_t n = e.patchCount, S = header.params.patches.samplesPerPatch, N = header.patchCount;
  for (uint32_t k = 0; k < n; ++k) {
    const float* emission = at<float>(p, l.patches + k * kChunkPatchBytes);
    if (!finite(emission, 3) || emission[0] < 0 || emission[1] < 0 || emission[2] < 0)
      return where + "patch " + std::to_string(e.firstPatch + k) + " has an invalid emission";
  }
  if (!finite(at<float>(p, l.samples), size_t(n) * S * 6)) return where + "a sample is not finite";
  std::string problem = rowsProblem("form-factor", n, at<uint32_t>(p, l.formFactorStarts),
                                    at<uint32_t>(p, l.formFactorColumns), at<float>(p, l.formFactorValues),
                                    e.formFactorNonZeros, N);
  if (problem.empty())
    problem = rowsProblem("sender-sample", n, at<uint32_t>(p, l.senderStarts), at<uint32_t>(p, l.senderColumns),
                          at<float>(p, l.senderValues), e.senderNonZeros, uint64_t(N) * S);
  return problem.empty() ? "" : where + problem;
}

std::string PatchStore::Impl::vertexProblem() const {
  const std::string where = name + ": vertex weights: ";
  const uint8_t* p = map + header.vertexOffset();
  if (bake::bakeChecksum(p, header.vertexBytes()) != header.vertexChecksum)
    return where + "checksum mismatch: the section is damaged";
  const auto* w = at<bake::VertexPatchWeights>(p, 0);
  for (uint32_t v = 0; v < header.renderVertices; ++v)
    for (int k = 0; k < 4; ++k)
      if (w[v].patch[k] >= header.patchCount || !(w[v].weight[k] >= 0 && w[v].weight[k] <= 1))
        return where + "vertex " + std::to_string(v) + " names patch " + std::to_string(w[v].patch[k]) +
               " with weight " + std::to_string(w[v].weight[k]) + " (" + std::to_string(header.patchCount) +
               " patches)";
  return "";
}

uint32_t PatchStore::Impl::requirePatch(uint32_t i) const {
  if (i >= header.patchCount)
    throw Error(name + ": patch " + std::to_string(i) + " of " + std::to_string(header.patchCount));
  const uint32_t c = i / header.patchesPerChunk;
  chunkChecks[c].require([&] { return chunkProblem(c); });
  return c;
}

const std::filesystem::path& PatchStore::path() const { return impl_->path; }
uint64_t PatchStore::sceneHash() const { return impl_->header.sceneHash; }
const StoreParams& PatchStore::params() const { return impl_->header.params; }
float PatchStore::patchSize() const { return impl_->header.patchSize; }
uint32_t PatchStore::patchCount() const { return impl_->header.patchCount; }
uint32_t PatchStore::samplesPerPatch() const { return impl_->header.params.patches.samplesPerPatch; }
uint32_t PatchStore::patchesPerChunk() const { return impl_->header.patchesPerChunk; }
uint32_t PatchStore::chunkCount() const { return impl_->header.chunkCount; }
uint32_t PatchStore::renderVertexCount() const { return impl_->header.renderVertices; }
uint32_t PatchStore::renderTriangleCount() const { return impl_->header.renderTriangles; }
uint64_t PatchStore::formFactorNonZeros() const { return impl_->header.formFactorNonZeros; }
uint64_t PatchStore::senderNonZeros() const { return impl_->header.senderNonZeros; }
uint64_t PatchStore::fileBytes() const { return impl_->mapBytes; }
std::span<const PatchSummary> PatchStore::summaries() const { return impl_->summaries; }

const StoreChunk& PatchStore::chunk(uint32_t c) const {
  if (c >= impl_->chunks.size())
    throw Error(impl_->name + ": chunk " + std::to_string(c) + " of " + std::to_string(impl_->chunks.size()));
  return impl_->chunks[c];
}

bake::Patch PatchStore::patch(uint32_t i) const {
  const uint32_t c = impl_->requirePatch(i);
  const PatchSummary& s = impl_->summaries[i];
  const uint8_t* record = impl_->chunkBytes(c) + impl_->layouts[c].patches +
                          uint64_t(i - impl_->chunks[c].firstPatch) * kChunkPatchBytes;
  bake::Patch p;
  p.centre = s.centre;
  p.area = s.area;
  p.normal = s.normal;
  p.albedo = s.albedo;
  std::memcpy(&p.emission, record, 12);
  std::memcpy(&p.material, record + 12, 4);
  return p;
}

std::span<const bake::PatchSample> PatchStore::samples(uint32_t i) const {
  const uint32_t c = impl_->requirePatch(i), S = samplesPerPatch();
  const uint64_t offset = impl_->layouts[c].samples + uint64_t(i - impl_->chunks[c].firstPatch) * S * kSampleBytes;
  return {at<bake::PatchSample>(impl_->chunkBytes(c), offset), S};
}

namespace {
StoreRow rowOf(const uint8_t* chunk, uint64_t starts, uint64_t columns, uint64_t values, uint32_t r) {
  const uint32_t* s = at<uint32_t>(chunk, starts);
  const size_t n = s[r + 1] - s[r];
  return {{at<uint32_t>(chunk, columns) + s[r], n}, {at<float>(chunk, values) + s[r], n}};
}
}  // namespace

StoreRow PatchStore::formFactorRow(uint32_t i) const {
  const uint32_t c = impl_->requirePatch(i);
  const ChunkLayout& l = impl_->layouts[c];
  return rowOf(impl_->chunkBytes(c), l.formFactorStarts, l.formFactorColumns, l.formFactorValues,
               i - impl_->chunks[c].firstPatch);
}

StoreRow PatchStore::senderRow(uint32_t i) const {
  const uint32_t c = impl_->requirePatch(i);
  const ChunkLayout& l = impl_->layouts[c];
  return rowOf(impl_->chunkBytes(c), l.senderStarts, l.senderColumns, l.senderValues, i - impl_->chunks[c].firstPatch);
}

void PatchStore::checkChunk(uint32_t c) const {
  chunk(c);  // the range
  impl_->chunkChecks[c].require([&] { return impl_->chunkProblem(c); });
}

std::string PatchStore::checkAll() const {
  try {
    for (uint32_t c = 0; c < chunkCount(); ++c) checkChunk(c);
    vertexWeights();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::span<const bake::VertexPatchWeights> PatchStore::vertexWeights() const {
  impl_->vertexCheck.require([&] { return impl_->vertexProblem(); });
  return {at<bake::VertexPatchWeights>(impl_->map, impl_->header.vertexOffset()), impl_->header.renderVertices};
}

std::string PatchStore::renderMeshMismatch(const scene::Scene& render) const {
  if (render.vertices.size() == renderVertexCount() && render.triangleCount() == renderTriangleCount()) return "";
  return "its render mesh has " + std::to_string(renderVertexCount()) + " vertices and " +
         std::to_string(renderTriangleCount()) + " triangles, this scene's " + std::to_string(render.vertices.size()) +
         " and " + std::to_string(render.triangleCount());
}

scene::Scene PatchStore::renderSceneFor(const scene::Scene& source) const {
  scene::Scene render = bake::refineScene(source, patchSize());
  if (std::string m = renderMeshMismatch(render); !m.empty())
    throw Error(impl_->name + ": does not fit this scene (" + m + ")");
  return render;
}

bake::PatchSet PatchStore::patchSet() const {
  bake::PatchSet set;
  set.patchSize = patchSize();
  set.samplesPerPatch = samplesPerPatch();
  set.patches.reserve(patchCount());
  set.samples.reserve(size_t(patchCount()) * samplesPerPatch());
  for (uint32_t i = 0; i < patchCount(); ++i) {
    set.patches.push_back(patch(i));
    const std::span<const bake::PatchSample> s = samples(i);
    set.samples.insert(set.samples.end(), s.begin(), s.end());
  }
  const std::span<const bake::VertexPatchWeights> w = vertexWeights();
  set.vertexWeights.assign(w.begin(), w.end());
  return set;
}

}  // namespace bounce::local
