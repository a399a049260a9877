#include "apps/bench/records.h"

#include <cstdio>
#include <fstream>
#include <thread>

#include "apps/bench/report.h"
#include "engine/error.h"

namespace bounce::bench {
namespace {

using json = nlohmann::json;

// The source tree's `git describe` now (the build's configure-time version if git or the
// tree is not there), so that records name the code that was measured.
std::string bounceVersion() {
  const std::string cmd = "git -C \"" + std::string(BOUNCE_SOURCE_DIR) + "\" describe --always --dirty 2>/dev/null";
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[128];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out.empty() ? std::string(BOUNCE_VERSION) : out;
}

std::string cpuName() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      const size_t c = line.find(':');
      return line.substr(c + 2) + " (" + std::to_string(std::thread::hardware_concurrency()) + " threads)";
    }
  return "unknown (" + std::to_string(std::thread::hardware_concurrency()) + " threads)";
}

}  // namespace

json newDocument(const vk::Context& ctx) {
  json doc;
  doc["bounce_version"] = bounceVersion();
  doc["device"] = ctx.deviceDescription();
  doc["cpu"] = cpuName();
  doc["records"] = json::array();
  doc["summary"] = json::array();
  doc["references"] = json::object();
  doc["form_factor_noise"] = json::array();
  return doc;
}

void save(const Options& o, json& doc) {
  markPareto(doc);
  {
    std::ofstream f(o.jsonPath);
    if (!f) throw Error(o.jsonPath + ": cannot write");
    f << doc.dump(2) << "\n";
  }
  writeCsv(o.csvPath, doc);
  if (!o.reportDir.empty()) writeHtml(o.reportDir, doc);
}

json summaryRecord(const std::string& scene, uint32_t patches, uint32_t rays, const SummaryInputs& in) {
  auto has = [](const std::map<int, double>& ms, int K) { return ms.count(K) > 0; };
  const auto &mb = in.mbMs, &iter = in.iterMs, &sparse = in.sparseMs;
  const auto &mbGather = in.mbGatherMs, &iterGather = in.iterGatherMs, &sparseGather = in.sparseGatherMs;
  json sum;
  sum["scene"] = scene;
  sum["patches"] = patches;
  sum["rays_per_patch"] = rays;
  if (has(mb, 1) && has(mb, 8)) sum["multibounce_k8_over_k1"] = mb.at(8) / mb.at(1);
  if (has(mb, 2) && has(mb, 8)) sum["multibounce_k8_over_k2"] = mb.at(8) / mb.at(2);
  if (has(mb, 3) && has(iter, 3)) sum["iterative_k3_over_multibounce_k3"] = iter.at(3) / mb.at(3);
  // The gathers alone: K x gi bounce against gi gather (inject and spread are the same passes).
  if (has(mbGather, 3) && has(iterGather, 3) && mbGather.at(3) > 0)
    sum["iterative_gather_k3_over_multibounce_gather_k3"] = iterGather.at(3) / mbGather.at(3);
  if (has(mb, 3) && has(sparse, 3)) sum["iterative_sparse_k3_over_multibounce_k3"] = sparse.at(3) / mb.at(3);
  if (has(mbGather, 3) && has(sparseGather, 3) && mbGather.at(3) > 0)
    sum["iterative_sparse_gather_k3_over_multibounce_gather_k3"] = sparseGather.at(3) / mbGather.at(3);
  if (has(mbGather, 1) && has(mbGather, 8) && mbGather.at(1) > 0)
    sum["multibounce_gather_k8_over_k1"] = mbGather.at(8) / mbGather.at(1);
  if (in.temporalMs > 0 && has(mb, in.temporalK))
    sum["multibounce_over_temporal_q32"] = mb.at(in.temporalK) / in.temporalMs;
  // gi gather over gi temporal prep + gi temporal, at Q = 32 (the temporal method's target)
  if (in.temporalGatherRatio > 0) sum["gather_over_temporal_q32"] = in.temporalGatherRatio;
  if (in.compressedBytes > 0) {
    sum["compression_ratio_inf"] = in.denseBytes / in.compressedBytes;
    sum["compressed_rel_error_mean_inf"] = in.errMean;
    sum["compressed_rel_error_max_inf"] = in.errMax;
    sum["compressed_rel_error_energy_inf"] = in.errEnergy;
    sum["compressed_rel_error_mean_lit_inf"] = in.errMeanLit;
  }
  return sum;
}

}  // namespace bounce::bench
