#pragma once
// The sweep's output document (docs/bench-records.md): the run's version, device and CPU,
// the records, a summary per scene, patch count and ray count, the references and the
// form factors' noise; written as JSON, CSV and (with --report) HTML after each patch count,
// so that an interrupted sweep keeps what it measured.
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/bench/options.h"
#include "engine/vk/context.h"

namespace bounce::bench {

// The document before the first record.
nlohmann::json newDocument(const vk::Context& ctx);

// Marks the Pareto front and writes JSON, CSV and the report.
void save(const Options& o, nlohmann::json& doc);

// What one bake's summary compares: per K the GI time of each method and of its gather
// passes alone (gatherPassMs), the temporal method's at Q = 32, and the compressed matrix of
// infinite bounces against the dense one.
struct SummaryInputs {
  std::map<int, double> mbMs, iterMs, sparseMs, mbGatherMs, iterGatherMs, sparseGatherMs;
  int temporalK = 0;                          // the K the temporal method samples
  double temporalMs = 0, temporalGatherRatio = 0;  // 0: not measured
  double denseBytes = 0, compressedBytes = 0;      // 0: no block16 matrix of infinite bounces
  double errMean = 0, errMax = 0, errEnergy = 0, errMeanLit = 0;
};

// The summary record of one bake: the ratios the targets name (multibounce_k8_over_k1, ...).
nlohmann::json summaryRecord(const std::string& scene, uint32_t patches, uint32_t rays, const SummaryInputs& sums);

}  // namespace bounce::bench
