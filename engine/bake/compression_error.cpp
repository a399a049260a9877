// The compression's error measures: the light of the compressed matrix against the exact one.
#include <algorithm>
#include <cmath>

#include "engine/bake/compression.h"
#include "engine/bake/products.h"
#include "engine/error.h"

namespace bounce::bake {

CompressionError measureCompressionError(const CompressedMatrix& compressed, const DenseRGB& exact,
                                         const std::vector<std::vector<glm::vec3>>& inputs, const SparseMatrix* F) {
  if (compressed.firstBounceSeparate && !F)
    throw Error("compression error: the matrix leaves the first bounce out and no form factors were given");
  if (compressed.n != exact.n)
    throw Error("compression error: a compressed " + std::to_string(compressed.n) + " x " +
                std::to_string(compressed.n) + " matrix against an exact " + std::to_string(exact.n) +
                " x " + std::to_string(exact.n) + " one");
  std::vector<CompressionError> parts;
  for (const auto& x : inputs)
    parts.push_back(
        compareLight(F ? multiplyTransport(compressed, *F, x) : multiply(compressed, x), multiply(exact, x)));
  return mergeCompressionErrors(parts);
}

CompressionError compareLight(const std::vector<glm::dvec3>& approx, const std::vector<glm::dvec3>& y) {
  if (approx.size() != y.size())
    throw Error("compare light: " + std::to_string(approx.size()) + " patches against " + std::to_string(y.size()));
  auto norm1 = [](const glm::dvec3& v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); };
  double mean = 0;
  for (const auto& v : y) mean += norm1(v);
  mean = y.empty() ? 0 : mean / double(y.size());
  CompressionError p;
  uint64_t lit = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    const double difference = norm1(approx[i] - y[i]);
    // DBL_MIN keeps an all-zero exact result finite: any difference then reads as huge.
    const double e = difference == 0 ? 0.0 : difference / std::max({norm1(y[i]), 1e-3 * mean, 1e-300});
    p.mean += e;
    p.max = std::max(p.max, e);
    if (norm1(y[i]) >= 0.01 * mean) p.meanLit += e, ++lit;
    p.difference += difference;
    p.light += norm1(y[i]);
  }
  p.samples = y.size();
  if (p.samples) p.mean /= double(p.samples);
  if (lit) p.meanLit /= double(lit);
  p.litShare = p.samples ? double(lit) / double(p.samples) : 0.0;
  p.energy = p.light > 0 ? p.difference / p.light : (p.difference > 0 ? 1.0 : 0.0);
  return p;
}

CompressionError mergeCompressionErrors(const std::vector<CompressionError>& parts) {
  CompressionError r;
  double lit = 0;
  for (const CompressionError& p : parts) {
    r.mean += p.mean * double(p.samples);
    r.max = std::max(r.max, p.max);
    r.meanLit += p.meanLit * p.litShare * double(p.samples);
    lit += p.litShare * double(p.samples);
    r.difference += p.difference;
    r.light += p.light;
    r.samples += p.samples;
  }
  if (r.samples) r.mean /= double(r.samples);
  if (lit > 0) r.meanLit /= lit;
  r.litShare = r.samples ? lit / double(r.samples) : 0.0;
  r.energy = r.light > 0 ? r.difference / r.light : (r.difference > 0 ? 1.0 : 0.0);
  return r;
}

}  // namespace bounce::bake
