#include "engine/bake/bake_file_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/bake/bake_file_bytes.h"

namespace bounce::bake::detail {
namespace {

bool finite(float v) { return std::isfinite(v); }
bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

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

bool emptySparse(const SparseMatrix& m) {
  return m.rows == 0 && m.cols == 0 && m.rowStart.empty() && m.column.empty() && m.value.empty();
}

// Patches, their triangles, samples and vertex weights.
std::string checkPatchSet(const PatchSet& ps) {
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
  return "";
}

// F: n x n, rows in order with ascending columns, finite values and statistics.
std::string checkFormFactors(const SparseMatrix& F, const FormFactorStats& st, uint64_t n) {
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
  for (double v : {st.rowSumMin, st.rowSumMax, st.rowSumMean, st.reciprocityError, st.seconds})
    if (!std::isfinite(v)) return "form-factor statistics are not finite";
  return "";
}

// An uncompressed bake: its dense matrix (and, as stored, no compressed one or alias tables).
std::string checkDenseMatrix(const Bake& b, bool otherMatrixEmpty) {
  const uint64_t n = b.patches.patches.size();
  const CompressedMatrix& M = b.matrix;
  const DenseRGB& D = b.dense;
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
  return "";
}

// A compressed bake: its matrix (validate(), for these patches and parameters), its alias
// tables where present (and, as stored, no dense matrix).
std::string checkCompressedMatrix(const Bake& b, bool otherMatrixEmpty) {
  const uint64_t n = b.patches.patches.size();
  const CompressedMatrix& M = b.matrix;
  const DenseRGB& D = b.dense;
  const uint32_t B = b.params.compression == Compression::Block8 ? 8 : 16;
  if (M.n != n) return "compressed matrix is for " + std::to_string(M.n) + " patches, not " + std::to_string(n);
  if (M.blockSize != B)
    return "block size " + std::to_string(M.blockSize) + " for compression " + compressionText(b.params.compression);
  if (M.firstBounceSeparate && b.params.firstBounce == FirstBounce::InMatrix)
    return "a first bounce outside the matrix that its parameters keep inside";
  if (!M.firstBounceSeparate && b.params.firstBounce == FirstBounce::Separate)
    return "a first bounce inside the matrix that its parameters keep outside";
  if (std::string e = validate(M); !e.empty()) return e;
  if (otherMatrixEmpty && (D.n != 0 || !D.channel[0].empty() || !D.channel[1].empty() || !D.channel[2].empty()))
    return "a dense matrix in a compressed bake";
  const RowAliasTables& T = b.aliasTables;
  if (!(T.n == 0 && T.rowWeight.empty() && T.entries.empty()))
    if (std::string e = checkRowAliasTables(T, M); !e.empty()) return e;
  return "";
}

// Sender samples: exactly where the first bounce is outside the matrix and they are asked
// for; patches x (patch, sample) columns whose sums per patch are F's entries.
std::string checkSenderSamples(const Bake& b) {
  const SparseMatrix& Fs = b.senderFormFactors;
  const bool wantsSenders =
      b.params.compression != Compression::None && b.matrix.firstBounceSeparate && b.params.senderSamples;
  if (!wantsSenders)
    return emptySparse(Fs) ? "" : "sender-sample form factors in a bake that does not use them";
  const uint64_t n = b.patches.patches.size(), S = b.patches.samplesPerPatch;
  if (Fs.rows != n || Fs.cols != n * S)
    return "sender-sample form factors are " + std::to_string(Fs.rows) + "x" + std::to_string(Fs.cols) + " for " +
           std::to_string(n) + " patches of " + std::to_string(S) + " samples";
  if (Fs.value.size() != Fs.column.size()) return "sender-sample values and columns differ in number";
  if (std::string e = checkOffsets(Fs.rowStart, n + 1, Fs.column.size(), "sender-sample rowStart"); !e.empty())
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
  return "";
}

// The vertex gather: exactly where its rays are asked for; vertices x patches of ray counts.
std::string checkVertexGather(const Bake& b) {
  const SparseMatrix& G = b.vertexGather;
  if (b.params.vertexGather.rays == 0) return emptySparse(G) ? "" : "a vertex gather in a bake made without one";
  const uint64_t n = b.patches.patches.size(), V = b.patches.vertexWeights.size();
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
        return "vertex-gather row " + std::to_string(r) + " has value " + floatText(G.value[k]) +
               ", not a ray count / " + std::to_string(b.params.vertexGather.rays);
    }
  return "";
}

std::string checkStageTimes(const Bake& b) {
  for (const auto& [name, seconds] : b.stageSeconds) {
    if (name.size() > kMaxStageName) return "stage name of " + std::to_string(name.size()) + " bytes";
    if (!(std::isfinite(seconds) && seconds >= 0)) return "stage '" + name + "' took " + floatText(seconds) + " s";
  }
  return "";
}

}  // namespace

std::string floatText(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

const char* compressionText(Compression c) {
  switch (c) {
    case Compression::None: return "none";
    case Compression::Block8: return "block8";
    case Compression::Block16: return "block16";
  }
  return "?";
}

std::string checkBake(const Bake& b, bool otherMatrixEmpty) {
  if (std::string e = checkPatchSet(b.patches); !e.empty()) return e;
  const uint64_t n = b.patches.patches.size();
  if (std::string e = checkFormFactors(b.formFactors, b.formFactorStats, n); !e.empty()) return e;
  if (std::string e = b.params.compression == Compression::None ? checkDenseMatrix(b, otherMatrixEmpty)
                                                                 : checkCompressedMatrix(b, otherMatrixEmpty);
      !e.empty())
    return e;
  if (std::string e = checkSenderSamples(b); !e.empty()) return e;
  if (std::string e = checkVertexGather(b); !e.empty()) return e;
  return checkStageTimes(b);
}

}  // namespace bounce::bake::detail
