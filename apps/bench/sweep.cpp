#include "apps/bench/sweep.h"

#include <algorithm>
#include <cstdio>
#include <random>

#include "apps/bench/bake_run.h"
#include "apps/bench/local_sweep.h"
#include "apps/bench/measure.h"
#include "apps/bench/records.h"
#include "apps/bench/temporal_sweep.h"
#include "apps/common/clock.h"
#include "engine/bake/products.h"

namespace bounce::bench {

using json = nlohmann::json;

json bouncesJson(int K) { return K < 0 ? json("inf") : json(K); }

json BakeRun::params() const {
  return {{"patches", p.size()}, {"target_patches", p.target}, {"rays_per_patch", rays}};
}

namespace {

// The largest K of --bounces, inf above all.
int largestBounces(const std::vector<int>& bounces) {
  return *std::max_element(bounces.begin(), bounces.end(),
                           [](int a, int c) { return (a < 0 ? 1000 : a) < (c < 0 ? 1000 : c); });
}

// The patch set of one target count on the refined scene, and the engine's direct-only frame
// of that render mesh (no bake: no GI), shared by every configuration's indirect-only image.
void buildPatchSet(SceneRun& s, PatchRun& p) {
  std::printf("%s: %u patches target\n", s.label.c_str(), p.target);
  const double t0 = cli::nowSeconds();
  const float size = bake::patchSizeForCount(s.source, p.target);
  p.render = bake::refineScene(s.source, size, s.progress);
  p.options.targetCount = p.target;
  p.options.samplesPerPatch = s.o.patchSamples;
  p.patches = bake::buildPatches(p.render, size, p.options, s.progress);
  p.seconds = cli::nowSeconds() - t0;
  for (const bake::Patch& patch : p.patches.patches) p.albedo.push_back(patch.albedo);
  if (s.accuracy) {
    passes::Renderer plain(s.ctx, p.render);
    passes::FrameParams f = s.frame;
    f.indirect = false;
    p.direct.direct = plain.renderOffscreen(f, s.extent, true).hdr;
  }
  p.largestK = largestBounces(s.o.bounces);
}

// The form factors of `run.rays` rays per patch, and the fields every record of the bake has.
void computeFormFactors(BakeRun& run) {
  SceneRun& s = run.s;
  bake::Bake& b = run.b;
  b.params.patches = run.p.options;
  b.params.formFactors.raysPerPatch = run.rays;
  b.params.formFactors.jobs = s.o.jobs;
  b.sceneHash = s.sceneHash;
  b.patches = run.p.patches;
  const double t0 = cli::nowSeconds();
  b.formFactors =
      bake::computeFormFactors(run.p.render, b.patches, b.params.formFactors, s.progress, &b.formFactorStats);
  run.formFactorSeconds = cli::nowSeconds() - t0;
  s.bar.finish();
  std::printf("  %u patches (%.2f s), %u rays: form factors %.2f s, %llu non-zeros, row sums %.4f..%.4f, "
              "reciprocity error %.4f\n",
              run.p.size(), run.p.seconds, run.rays, run.formFactorSeconds,
              (unsigned long long)b.formFactors.nonZeros(), b.formFactorStats.rowSumMin, b.formFactorStats.rowSumMax,
              b.formFactorStats.reciprocityError);
  run.base["scene"] = s.label;
  run.base["resolution"] = {s.extent.width, s.extent.height};
  run.base["frames"] = s.o.frames;
  run.base["patch_samples"] = s.o.patchSamples;  // light-injection (and sender) samples per patch
  // The random B0 of the compression error and the form-factor noise (the same for every ray count).
  run.random.resize(run.p.size());
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (glm::vec3& v : run.random) v = {u(rng), u(rng), u(rng)};
}

// The classic gather: K products with the dense F per frame, or with F's non-zeros alone.
void sweepIterative(BakeRun& run, int K) {
  SceneRun& s = run.s;
  for (const bool sparse : {false, true}) {
    const char* method = sparse ? "iterative-sparse" : "iterative";
    if (K <= 0 || !wants(s.o, method)) continue;
    passes::RendererSettings settings;
    settings.gi.method = passes::GiMethod::Iterative;
    settings.gi.iterativeBounces = K;
    settings.gi.iterativeSparse = sparse;
    passes::Renderer r(s.ctx, run.p.render, settings, &run.b);
    const Timing t = measure(r, s.frame, s.extent, s.o.frames);
    json rec = run.base;
    rec["method"] = method;
    rec["params"] = run.params();
    rec["params"]["bounces"] = K;
    rec.update(timingJson(t));
    rec["gi_bytes"] = r.radiosity()->bytes();
    rec["bake_s"] = {{"patches", run.p.seconds}, {"form factors", run.formFactorSeconds}};
    if (sparse) rec["form_factor_entries"] = run.b.formFactors.nonZeros();
    addAccuracy(s, r, run.p.direct, rec);
    (sparse ? run.summary.sparseMs : run.summary.iterMs)[K] = t.giMs;
    (sparse ? run.summary.sparseGatherMs : run.summary.iterGatherMs)[K] = gatherPassMs(rec);
    std::printf("  %-16s K=%-3d    gi %7.3f ms  frame %7.3f ms", method, K, t.giMs, t.frameMs);
    if (rec.contains("ssim"))
      std::printf("  SSIM %.4f  indirect %.4f", rec["ssim"].get<double>(), rec["ssim_indirect"].get<double>());
    std::printf("\n");
    s.out["records"].push_back(rec);
  }
}

// Every method's records of the matrix of K bounces.
void sweepBounces(BakeRun& run, int K) {
  SceneRun& s = run.s;
  stopIfInterrupted();
  bake::TransportStats stats;
  const std::vector<bake::DenseRGB> T =
      bake::transportMatrices(run.b.formFactors, run.p.albedo, {K}, s.o.jobs, s.progress, &stats);
  s.bar.finish();
  sweepMultiBounce(run, K, T[0], stats);
  if (K == run.summary.temporalK && !run.b0.empty())
    run.p.lightByRays[run.rays] = {bake::multiply(T[0], run.b0), bake::multiply(T[0], run.random)};
  sweepIterative(run, K);
}

// The temporal records on the block16 matrix of the largest K, and the summary's ratios of
// the gathers to the temporal method at Q = 32.
void sweepTemporalOf(BakeRun& run) {
  SceneRun& s = run.s;
  bake::Bake& b = run.b;
  const int K = run.summary.temporalK;
  b.params.bounces = K;
  b.params.compression = bake::Compression::Block16;
  b.matrix = std::move(run.temporalMatrix);
  b.dense = {};
  json base = run.base;
  base["params"] = run.params();
  base["params"]["bounces"] = bouncesJson(K);
  base["params"]["compression"] = "block16";
  base["bake_s"] = {{"patches", run.p.seconds}, {"form factors", run.formFactorSeconds}};
  sweepTemporal(s, run.p.render, b, run.temporalExact, run.p.direct, base);
  double gather = 0, temporalGatherMs = 0;
  for (const json& r : s.out["records"])
    if (r["scene"] == s.label && r["params"]["patches"] == run.p.size() && r["params"]["rays_per_patch"] == run.rays) {
      if (r["method"] == "multibounce" && r["params"]["compression"] == "block16" &&
          r["params"]["bounces"] == bouncesJson(K))
        gather = gatherPassMs(r);
      if (r["method"] == "temporal" && r["params"]["Q"] == 32 && r["params"]["w"] == s.o.blends.front()) {
        run.summary.temporalMs = r["gi_ms"].get<double>();
        temporalGatherMs = gatherPassMs(r);
      }
    }
  if (temporalGatherMs > 0) run.summary.temporalGatherRatio = gather / temporalGatherMs;
}

// One bake of the patch set: its form factors, every K's records, the temporal records and
// the summary.
void sweepRays(SceneRun& s, PatchRun& p, uint32_t rays) {
  BakeRun run{s, p, rays};
  run.summary.temporalK = p.largestK;
  computeFormFactors(run);
  for (int K : s.o.bounces) sweepBounces(run, K);
  if (!run.temporalExact.empty()) sweepTemporalOf(run);
  const json sum = summaryRecord(s.label, p.size(), rays, run.summary);
  std::printf("  summary: %s\n", sum.dump().c_str());
  s.out["summary"].push_back(sum);
  save(s.o, s.out);
}

// The form factors' Monte Carlo noise: the uncompressed light of each ray count against
// the largest ray count's (itself noisy, less so), per patch as the compression error.
void formFactorNoise(SceneRun& s, const PatchRun& p) {
  if (p.lightByRays.size() < 2) return;
  const auto& [maxRays, best] = *p.lightByRays.rbegin();
  for (const auto& [rays, light] : p.lightByRays) {
    if (rays == maxRays) continue;
    const bake::CompressionError es = bake::compareLight(light[0], best[0]);
    const bake::CompressionError er = bake::compareLight(light[1], best[1]);
    json rec = {{"scene", s.label}, {"patches", p.size()}, {"rays_per_patch", rays}, {"against_rays", maxRays},
                {"bounces", bouncesJson(p.largestK)}};
    rec["scene_light"] = {{"mean", es.mean}, {"mean_lit", es.meanLit}, {"energy", es.energy}};
    rec["random_light"] = {{"mean", er.mean}, {"mean_lit", er.meanLit}, {"energy", er.energy}};
    std::printf("  form-factor noise, %u rays against %u: scene light %.2f %% per patch (lit %.2f %%, "
                "light-weighted %.2f %%), random B0 %.2f %%\n",
                rays, maxRays, 100 * es.mean, 100 * es.meanLit, 100 * es.energy, 100 * er.mean);
    s.out["form_factor_noise"].push_back(rec);
  }
  save(s.o, s.out);
}

}  // namespace

void sweepScene(const vk::Context& ctx, const Options& o, const std::string& name, json& out, cli::ProgressBar& bar,
                const bake::Progress& progress) {
  SceneRun s{o, ctx, bar, progress, out};
  openScene(s, name);
  const bool global =
      wants(o, "multibounce") || wants(o, "iterative") || wants(o, "iterative-sparse") || wants(o, "temporal");
  if (global) {
    if (s.accuracy) loadReference(s, name);
    for (uint32_t target : patchTargets(o, name)) {
      PatchRun p;
      p.target = target;
      buildPatchSet(s, p);
      for (uint32_t rays : o.rays) sweepRays(s, p, rays);
      formFactorNoise(s, p);
    }
  }
  if (wants(o, "local")) sweepLocal(s, name);
}

}  // namespace bounce::bench
