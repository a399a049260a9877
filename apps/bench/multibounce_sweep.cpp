// The multi-bounce records of one bake and K: the matrix in every format of the sweep, each
// gathered, timed and compared, and the vertex gather on the block16 matrix of the largest K.
#include <algorithm>
#include <cstdio>

#include "apps/bench/bake_run.h"
#include "apps/bench/measure.h"
#include "apps/common/clock.h"

namespace bounce::bench {
namespace {

using json = nlohmann::json;

// One way to store the matrix: a compression and, for the block formats, the drop budget,
// where the first bounce is kept, and whether it is gathered over sender samples.
struct Format {
  bake::Compression c;
  float dropBudget;
  bake::FirstBounce firstBounce;
  bool senderSamples;
};

std::vector<Format> formatsOf(const BakeRun& run, int K) {
  const Options& o = run.s.o;
  std::vector<bake::Compression> compressions =
      wants(o, "multibounce") ? o.compressions : std::vector<bake::Compression>{};
  const bool forTemporal = wants(o, "temporal") && K == run.summary.temporalK;
  if (forTemporal &&
      std::find(compressions.begin(), compressions.end(), bake::Compression::Block16) == compressions.end())
    compressions.push_back(bake::Compression::Block16);  // measured, even if not asked for
  std::vector<Format> formats;
  for (bake::Compression c : compressions)
    if (c == bake::Compression::None) formats.push_back({c, 0.0f, bake::FirstBounce::InMatrix, false});
    else
      for (float d : o.dropBudgets)
        for (bake::FirstBounce f : o.firstBounces)
          for (bool sv : o.senderSamples) formats.push_back({c, d, f, sv});
  return formats;
}

// The first drop budget's, first-bounce mode's and sender setting's records feed the
// summaries, the temporal method and the vertex gather.
bool isFirst(const Options& o, const Format& f) {
  return f.c == bake::Compression::None ||
         (f.dropBudget == o.dropBudgets.front() && f.firstBounce == o.firstBounces.front() &&
          f.senderSamples == o.senderSamples.front());
}

// Puts the matrix T of K bounces in format f into run.b; the compression's seconds, or a
// negative number where f gives the same matrix as a format before it (a sender setting
// where the first bounce stays in the matrix).
double storeMatrix(BakeRun& run, int K, const Format& f, const bake::DenseRGB& T) {
  const Options& o = run.s.o;
  bake::Bake& b = run.b;
  b.params.bounces = K;
  b.params.compression = f.c;
  b.params.dropBudget = f.dropBudget;
  b.params.firstBounce = f.c == bake::Compression::None ? bake::FirstBounce::Auto : f.firstBounce;
  if (f.c == bake::Compression::None) {
    b.dense = T;
    b.matrix = {};
    return 0;
  }
  double t0 = cli::nowSeconds();
  const uint32_t blockSize = f.c == bake::Compression::Block8 ? 8 : 16;
  const bool separate = bake::separatesFirstBounce(f.firstBounce, K, b.formFactors, T, blockSize);
  if (!separate && f.senderSamples != o.senderSamples.front()) return -1;
  if (separate) {
    bake::DenseRGB rest = T;  // T stays for the other formats and the error measures
    b.matrix = bake::compressWithoutFirstBounce(rest, b.formFactors, blockSize, o.jobs, f.dropBudget);
  } else {
    b.matrix = bake::compressMatrix(T, blockSize, o.jobs, f.dropBudget);
  }
  const double compressSeconds = cli::nowSeconds() - t0;
  b.dense = {};
  b.params.senderSamples = f.senderSamples;
  b.senderFormFactors = {};
  if (separate && f.senderSamples) {
    if (run.senderFormFactors.rowStart.empty()) {  // once per patch set and ray count
      t0 = cli::nowSeconds();
      run.senderFormFactors =
          bake::computeSenderSampleFormFactors(run.p.render, b.patches, b.params.formFactors, run.s.progress);
      run.senderSeconds = cli::nowSeconds() - t0;
      run.s.bar.finish();
    }
    b.senderFormFactors = run.senderFormFactors;
  }
  return compressSeconds;
}

// The block format's fields: its blocks, the first bounce's place, and the compressed
// matrix's error against T per input - the scene's B0 (sunlight leaves many patches dark)
// and a random one - and both.
void compressionFields(BakeRun& run, int K, const Format& f, bool first, const bake::DenseRGB& T,
                       double compressSeconds, json& rec) {
  const bake::Bake& b = run.b;
  rec["params"]["drop_budget"] = f.dropBudget;
  rec["params"]["first_bounce"] = bake::firstBounceName(f.firstBounce);
  rec["first_bounce_separate"] = b.matrix.firstBounceSeparate;
  if (b.matrix.firstBounceSeparate) {
    rec["params"]["sender_samples"] = f.senderSamples;
    if (f.senderSamples) {
      rec["sender_form_factor_entries"] = b.senderFormFactors.nonZeros();
      rec["bake_s"]["sender samples"] = run.senderSeconds;
    }
  }
  rec["matrix_blocks"] = b.matrix.blockCount();
  rec["matrix_blocks_full"] = uint64_t(b.matrix.blockRows) * b.matrix.blockRows;
  rec["bake_s"]["compression"] = compressSeconds;
  const bake::CompressionError es = bake::measureCompressionError(b.matrix, T, {run.b0}, &b.formFactors);
  const bake::CompressionError er = bake::measureCompressionError(b.matrix, T, {run.random}, &b.formFactors);
  const bake::CompressionError e = bake::mergeCompressionErrors({es, er});
  rec["rel_error_mean"] = e.mean;
  rec["rel_error_max"] = e.max;
  rec["rel_error_energy"] = e.energy;     // sum |error| / sum |exact| over patches
  rec["rel_error_mean_lit"] = e.meanLit;  // patches with at least 1 % of the mean light
  rec["rel_error_lit_share"] = e.litShare;
  auto fields = [](const bake::CompressionError& x) {
    return json{{"mean", x.mean}, {"max", x.max}, {"energy", x.energy}, {"mean_lit", x.meanLit}};
  };
  rec["rel_error_scene"] = fields(es);
  rec["rel_error_random"] = fields(er);
  // With the first bounce outside, F's entries beside the blocks are part of its cost.
  rec["matrix_bytes"] = bake::storedBytes(b.matrix, b.formFactors);
  if (K == bake::kInfiniteBounces && f.c == bake::Compression::Block16 && first) {
    SummaryInputs& sum = run.summary;
    sum.denseBytes = double(T.bytes()), sum.compressedBytes = rec["matrix_bytes"].get<double>();
    sum.errMean = e.mean, sum.errMax = e.max, sum.errEnergy = e.energy, sum.errMeanLit = e.meanLit;
  }
}

void printAccuracy(const json& rec) {
  if (rec.contains("ssim"))
    std::printf("  SSIM %.4f  indirect %.4f", rec["ssim"].get<double>(), rec["ssim_indirect"].get<double>());
  std::printf("\n");
}

void printRecord(const BakeRun& run, int K, const Format& f, const Timing& t, const json& rec) {
  const bake::Bake& b = run.b;
  std::printf("  multibounce K=%-3s %-7s", bake::bouncesName(K).c_str(), bake::compressionName(f.c).c_str());
  if (f.c != bake::Compression::None)
    std::printf(" drop %.4g (%.1f %% of blocks)%s", f.dropBudget,
                100.0 * double(b.matrix.blockCount()) / (double(b.matrix.blockRows) * b.matrix.blockRows),
                !b.matrix.firstBounceSeparate ? "" : b.senderFormFactors.rowStart.empty() ? " + F" : " + F samples");
  std::printf(" gi %7.3f ms  frame %7.3f ms", t.giMs, t.frameMs);
  printAccuracy(rec);
}

// The same matrix with the vertex gather: one record per --vertex-gather above 0, each a copy
// of the matrix's record `rec` with its own timing, bytes and accuracy.
void sweepVertexGather(BakeRun& run, int K, const json& rec) {
  SceneRun& s = run.s;
  bake::Bake& b = run.b;
  for (uint32_t vg : s.o.vertexGather) {
    if (vg == 0) continue;
    stopIfInterrupted();
    b.params.vertexGather.rays = vg;
    b.params.vertexGather.seed = b.params.formFactors.seed;
    b.params.vertexGather.jobs = s.o.jobs;
    const double t0 = cli::nowSeconds();
    b.vertexGather = bake::computeVertexGather(run.p.render, b.patches, b.params.vertexGather, s.progress);
    const double vgSeconds = cli::nowSeconds() - t0;
    s.bar.finish();
    passes::Renderer rv(s.ctx, run.p.render, {}, &b);
    const Timing tv = measure(rv, s.frame, s.extent, s.o.frames);
    json vrec = rec;
    vrec["params"]["vertex_gather_rays"] = vg;
    vrec.update(timingJson(tv));
    vrec["gi_bytes"] = rv.radiosity()->bytes();
    vrec["bake_s"]["vertex gather"] = vgSeconds;
    vrec["vertex_gather_entries"] = b.vertexGather.value.size();
    addAccuracy(s, rv, run.p.direct, vrec);
    std::printf("  multibounce K=%-3s %-7s vertex gather %u rays: gi %7.3f ms  frame %7.3f ms",
                bake::bouncesName(K).c_str(), bake::compressionName(bake::Compression::Block16).c_str(), vg, tv.giMs,
                tv.frameMs);
    printAccuracy(vrec);
    s.out["records"].push_back(vrec);
    b.vertexGather = {};
    b.params.vertexGather = {};
  }
}

}  // namespace

void sweepMultiBounce(BakeRun& run, int K, const bake::DenseRGB& T, const bake::TransportStats& stats) {
  SceneRun& s = run.s;
  const Options& o = s.o;
  const bool forTemporal = wants(o, "temporal") && K == run.summary.temporalK;
  for (const Format& f : formatsOf(run, K)) {
    const bool first = isFirst(o, f);
    const double compressSeconds = storeMatrix(run, K, f, T);
    if (compressSeconds < 0) continue;  // the same record again
    passes::Renderer r(s.ctx, run.p.render, {}, &run.b);
    if (run.b0.empty()) {
      r.renderOffscreen(s.frame, s.extent, false);
      run.b0 = r.radiosity()->readPrimary();
      measure(r, s.frame, s.extent, o.frames);  // warm-up (shader compilation, caches), not recorded
    }
    const Timing t = measure(r, s.frame, s.extent, o.frames);
    json rec = run.base;
    rec["method"] = "multibounce";
    rec["params"] = run.params();
    rec["params"]["bounces"] = bouncesJson(K);
    rec["params"]["compression"] = bake::compressionName(f.c);
    rec.update(timingJson(t));
    rec["gi_bytes"] = r.radiosity()->bytes();
    rec["bake_s"] = {{"patches", run.p.seconds}, {"form factors", run.formFactorSeconds}, {"transport", stats.seconds}};
    rec["matrix_bytes_dense_rgb_fp32"] = T.bytes();
    if (f.c != bake::Compression::None) {
      compressionFields(run, K, f, first, T, compressSeconds, rec);
      if (f.c == bake::Compression::Block16 && first)
        run.summary.mbMs[K] = t.giMs, run.summary.mbGatherMs[K] = gatherPassMs(rec);
    } else {
      rec["matrix_bytes"] = T.bytes();
    }
    addAccuracy(s, r, run.p.direct, rec);
    if (forTemporal && f.c == bake::Compression::Block16 && first) {
      run.temporalMatrix = run.b.matrix;
      run.temporalExact = r.radiosity()->readIrradiance();
    }
    printRecord(run, K, f, t, rec);
    s.out["records"].push_back(rec);
    if (K == run.summary.temporalK && f.c == bake::Compression::Block16 && first) sweepVertexGather(run, K, rec);
  }
}

}  // namespace bounce::bench
