#include "apps/bench/local_sweep.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <numeric>

#include "apps/bench/measure.h"
#include "apps/bench/reference_cache.h"
#include "apps/bench/records.h"
#include "apps/common/clock.h"
#include "engine/bake/bake_scene.h"
#include "engine/camera/camera_path_file.h"
#include "engine/camera/scene_view.h"
#include "engine/local/store_bake.h"
#include "engine/metrics/metrics.h"
#include "engine/profile/timing_stats.h"
#include "passes/local_matrix/local_radiosity.h"

namespace bounce::bench {

using json = nlohmann::json;

namespace {

// A frame of the walk: its camera and lights, and whether SSIM is measured there.
struct WalkFrame {
  passes::FrameParams params;
  bool sampled = false;
  FrameSet reference;  // when sampled and accurate
};

// The scene's walk: --camera-path, or the one its content comes with; a still camera otherwise.
std::unique_ptr<camera::CameraPath> walkPath(const Options& o, const std::string& name) {
  std::filesystem::path file = o.cameraPath;
  const std::filesystem::path paths = std::filesystem::path(BOUNCE_CONTENT_DIR) / "camera-paths";
  if (file.empty()) {
    if (name == "sponza") file = paths / "sponza-walk.json";
    else if (name == "cornell-box") file = paths / "cornell-orbit.json";
    else if (std::filesystem::path(name).stem().string().rfind("corridor-", 0) == 0) file = paths / "corridor-walk.json";
  }
  if (file.empty()) return nullptr;
  return std::make_unique<camera::CameraPath>(camera::loadCameraPath(file));
}

// The frames of the walk, a quarter, half and three quarters along it sampled (with their
// references when the sweep measures accuracy).
std::vector<WalkFrame> walkFrames(SceneRun& s, const std::string& name) {
  const std::unique_ptr<camera::CameraPath> path = walkPath(s.o, name);
  const uint32_t count = s.o.localFrames;
  std::vector<WalkFrame> frames(count);
  for (uint32_t f = 0; f < count; ++f) {
    WalkFrame& w = frames[f];
    w.params = s.frame;
    if (path) {
      w.params.camera = path->evaluateAtFrame(f, count);
      w.params.lights = camera::lightsAt(s.frame.lights, path.get(), path->timeAtFrame(f, count));
    }
    w.sampled = count < 4 ? f + 1 == count : (f == count / 4 || f == count / 2 || f == 3 * count / 4);
    if (!w.sampled || !s.accuracy) continue;
    ReferenceRequest req{&s.source, s.sceneHash, w.params.camera, w.params.lights};
    req.settings.width = s.extent.width;
    req.settings.height = s.extent.height;
    req.settings.spp = referenceSpp(s.o, name);
    req.settings.jobs = s.o.jobs;
    std::string log;
    const pathtrace::ProgressFn progress = [&s](const pathtrace::PathTraceProgress& p) {
      s.bar.report("reference", double(p.samplesDone) / p.samplesTotal);
    };
    const ReferenceImages ref = loadOrRenderReference(s.o.referenceCache, req, progress, &g_interrupted, &log);
    s.bar.finish();
    std::printf("%s: walk frame %u: reference %s\n", s.label.c_str(), f, log.c_str());
    w.reference = {ref.full, ref.direct, ref.indirect};
  }
  return frames;
}

// Our frame at a sampled frame of the walk (full, then direct only) against its reference;
// with `imageId` and a report, its images beside the report as the other records' are.
json frameAccuracy(SceneRun& s, passes::Renderer& r, const WalkFrame& w, const std::string& imageId = {}) {
  FrameSet ours;
  ours.full = r.renderOffscreen(w.params, s.extent, true).hdr;
  passes::FrameParams direct = w.params;
  direct.indirect = false;
  ours.direct = r.renderOffscreen(direct, s.extent, true).hdr;
  ours.indirect = indirectOf(ours.full, ours.direct);
  json fields = accuracyFields(ours, w.reference, s.display);
  if (!imageId.empty() && !s.imageDir.empty()) fields["images"] = saveImages(s, imageId, ours, w.reference);
  return fields;
}

// The per-frame accuracy fields (accuracyFields') as arrays "<key>_frames", each with the
// smallest value as "<key>" (a target holds at every sampled frame, or not) and "<key>_mean".
void addFrameAccuracy(const std::vector<json>& perFrame, const std::string& prefix, json& rec) {
  if (perFrame.empty()) return;
  for (const auto& [key, first] : perFrame.front().items()) {
    if (!first.is_number()) continue;
    std::vector<double> v;
    for (const json& f : perFrame)
      if (f.contains(key)) v.push_back(f[key].get<double>());
    rec[prefix + key + "_frames"] = v;
    rec[prefix + key] = *std::min_element(v.begin(), v.end());
    rec[prefix + key + "_mean"] = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  }
}

// The global matrix's SSIM at the sampled frames (--local-global-patches), for comparison.
std::vector<json> globalAccuracy(SceneRun& s, const std::vector<WalkFrame>& frames) {
  std::vector<json> out;
  if (!s.accuracy || s.o.localGlobalPatches == 0) return out;
  bake::BakeParams params;
  params.patches.targetCount = s.o.localGlobalPatches;
  params.formFactors.raysPerPatch = s.o.rays.back();
  params.formFactors.jobs = s.o.jobs;
  scene::Scene render;
  const bake::Bake global = bake::bakeScene(s.source, params, &render, s.progress);
  s.bar.finish();
  passes::Renderer r(s.ctx, render, {}, &global);
  for (const WalkFrame& w : frames)
    if (w.sampled) out.push_back(frameAccuracy(s, r, w));
  std::printf("  global matrix, %zu patches, at the sampled frames: SSIM", global.patches.size());
  for (const json& f : out) std::printf(" %.4f", f.value("ssim", 0.0));
  std::printf("\n");
  return out;
}

// How long a patch that came into range waits for the set: per frame of the walk the budget's
// core (its 90 % most important patches, without hysteresis) against the operator in use.
struct LagTracker {
  static constexpr int kOut = -1, kIn = -2;  // outside the core; in the core and in the set
  std::vector<int> state;  // per patch: kOut, kIn, or the frame it joined the core
  uint32_t worst = 0, count = 0;
  double sum = 0;
  void frame(uint32_t f, const std::vector<float>& score, uint32_t core, const std::vector<uint8_t>& member) {
    if (state.empty()) state.assign(score.size(), kOut);
    std::vector<uint32_t> order(score.size());
    std::iota(order.begin(), order.end(), 0u);
    std::nth_element(order.begin(), order.begin() + (core - 1), order.end(),
                     [&](uint32_t a, uint32_t b) { return score[a] > score[b]; });
    std::vector<uint8_t> inCore(score.size(), 0);
    for (uint32_t k = 0; k < core; ++k) inCore[order[k]] = 1;
    for (uint32_t p = 0; p < score.size(); ++p) {
      int& st = state[p];
      if (!inCore[p]) st = kOut;
      else if (st == kOut) st = member[p] ? record(0), kIn : int(f);
      else if (st >= 0 && member[p]) record(f - uint32_t(st)), st = kIn;
    }
  }
  void record(uint32_t lag) {
    worst = std::max(worst, lag);
    sum += lag;
    ++count;
  }
  // Patches of the core still waiting at the end count with their wait so far.
  uint32_t maxLag(uint32_t frames) const {
    uint32_t m = worst;
    for (int st : state)
      if (st >= 0) m = std::max(m, frames - uint32_t(st));
    return m;
  }
};

struct StoreRun {
  std::optional<local::PatchStore> store;
  scene::Scene render;
  bake::PatchSet patches;
  std::vector<local::PatchSite> sites;
  json bake;
};

StoreRun openStore(SceneRun& s, uint32_t target, uint32_t rays) {
  StoreRun run;
  local::StoreParams params;
  params.patches.targetCount = target;
  params.patches.samplesPerPatch = s.o.patchSamples;
  params.formFactors.raysPerPatch = rays;
  const std::filesystem::path file =
      s.o.storeCache / (slug(s.label) + "-" + std::to_string(target) + "-" + std::to_string(rays) + ".bounce-store");
  local::StoreBakeOptions bo;
  bo.jobs = s.o.jobs;
  std::string log;
  const double t0 = cli::nowSeconds();
  run.store = local::openOrBakeStore(file, s.source, params, bo, s.progress, &log);
  s.bar.finish();
  std::printf("%s", log.c_str());
  run.bake["store"] = cli::nowSeconds() - t0;
  run.render = run.store->renderSceneFor(s.source);
  run.patches = run.store->patchSet();
  for (const bake::Patch& p : run.patches.patches) run.sites.push_back({p.centre, p.area});
  return run;
}

// One walk with the local chain of `budget` slots and `ops` patches an update.
json walkRecord(SceneRun& s, StoreRun& st, const std::vector<WalkFrame>& frames, uint32_t budget, uint32_t ops,
                const json& base) {
  const local::PatchStore& store = *st.store;
  passes::LocalGiOptions lo;
  lo.streamer.set.budget = std::min(budget, store.patchCount());
  lo.streamer.set.maxSwaps = ops;
  auto rows = [&store](uint32_t p) {
    const local::StoreRow r = store.formFactorRow(p);
    return local::RowView{r.columns, r.values};
  };
  auto chain = std::make_unique<passes::LocalRadiosity>(s.ctx, st.patches, uint32_t(st.render.vertices.size()), rows, lo);
  passes::LocalRadiosity& gi = *chain;
  passes::Renderer r(s.ctx, st.render, {}, std::move(chain));
  const local::LocalSet scorer(st.sites, lo.streamer.set);
  // The set fills at the walk's first camera before the walk (as a level loads): small frames
  // until the operator in use holds the whole budget.
  std::vector<double> frameMs, updateMs, snapshotMs;
  double patchSeconds = 0, prepareMax = 0, driftMax = 0;
  uint32_t stalls = 0, patchesChanged = 0, walkGiFrames = 0;
  uint64_t lastVersion = 0;
  auto noteSnapshot = [&] {  // the updates of the operators put in use, filling or walking
    const auto& inUse = gi.inUse();
    if (!inUse || inUse->version == lastVersion) return;
    updateMs.push_back(1e3 * inUse->updateSeconds);
    snapshotMs.push_back(1e3 * inUse->snapshotSeconds);
    patchSeconds += inUse->updateSeconds;
    patchesChanged += inUse->changed;
    driftMax = std::max(driftMax, inUse->drift);
    lastVersion = inUse->version;
  };
  const double fillStart = cli::nowSeconds();
  uint32_t fillFrames = 0;
  std::vector<profile::FrameTiming> giFrames;  // every frame that ran the local passes, filling or walking
  auto timeFrame = [&](bool* ranGi) {
    profile::FrameTiming t;
    double end = 0;
    *ranGi = false;
    for (const fg::PassTiming& pt : r.timings()) {
      t.passes.push_back({pt.name, pt.startMs, pt.durationMs});
      end = std::max(end, pt.startMs + pt.durationMs);
      *ranGi = *ranGi || pt.name == "gi local gather";
    }
    t.gpuMs = end;
    if (*ranGi) giFrames.push_back(t);
    return end;
  };
  auto full = [&] {
    const auto& s = gi.inUse();
    return s && uint32_t(std::count_if(s->patchInSlot.begin(), s->patchInSlot.end(), [](int p) { return p >= 0; })) ==
                    lo.streamer.set.budget;
  };
  while (!full() && cli::nowSeconds() - fillStart < 3600) {
    stopIfInterrupted();
    if (const auto e = gi.error()) throw Error(*e);
    r.renderOffscreen(frames.front().params, {32, 32}, false);
    bool ranGi = false;
    timeFrame(&ranGi);
    noteSnapshot();
    ++fillFrames;
  }
  const double fillSeconds = cli::nowSeconds() - fillStart;
  LagTracker lag;
  std::vector<json> accuracy;
  for (uint32_t f = 0; f < frames.size(); ++f) {
    stopIfInterrupted();
    const WalkFrame& w = frames[f];
    r.renderOffscreen(w.params, s.extent, false);
    bool ranGi = false;
    frameMs.push_back(timeFrame(&ranGi));
    walkGiFrames += ranGi;
    prepareMax = std::max(prepareMax, gi.lastPrepareMs());
    if (gi.lastPrepareMs() > 2.0) ++stalls;  // the frame thread never waits: this would show it
    noteSnapshot();
    std::vector<uint8_t> member(store.patchCount(), 0);
    if (const auto& inUse = gi.inUse())
      for (int p : inUse->patchInSlot)
        if (p >= 0) member[p] = 1;
    lag.frame(f, scorer.scores({w.params.camera.position, w.params.camera.forward()}),
              std::max(1u, uint32_t(0.9 * lo.streamer.set.budget)), member);
    // The images of the middle sampled frame go to the report.
    const std::string id = f == frames.size() / 2 ? slug(s.label) + "-local-" + std::to_string(budget) + "-" +
                                                        std::to_string(ops) + "-" + std::to_string(st.patches.size())
                                                  : std::string();
    if (w.sampled && s.accuracy) accuracy.push_back(frameAccuracy(s, r, w, id));
  }
  const local::LocalStreamer::Check check = gi.streamer().check();
  if (const auto e = gi.error()) throw Error(*e);
  json rec = base;
  rec["method"] = "local";
  rec["params"]["local_patches"] = lo.streamer.set.budget;
  rec["params"]["ops_budget"] = ops;
  rec["frames"] = frames.size();
  rec["gi_frames"] = walkGiFrames;  // of the walk; gi_ms and pass_ms also count the fill's
  std::vector<double> giMs;
  for (const profile::FrameTiming& t : giFrames) {
    double sum = 0;
    for (const auto& pt : t.passes)
      if (pt.pass.rfind("gi ", 0) == 0) sum += pt.gpuMs;
    giMs.push_back(sum);
  }
  if (!giMs.empty()) rec["gi_ms"] = profile::computeStats(giMs).medianMs;
  rec["frame_ms"] = profile::computeStats(frameMs).medianMs;
  for (const profile::PassStats& p : profile::computePassStats(giFrames)) rec["pass_ms"][p.pass] = p.stats.medianMs;
  rec["gi_bytes"] = r.gi()->bytes();
  rec["updates"] = updateMs.size();  // operators put in use, filling and walking
  if (!updateMs.empty()) {
    rec["update_ms"] = std::accumulate(updateMs.begin(), updateMs.end(), 0.0) / double(updateMs.size());
    rec["update_ms_max"] = *std::max_element(updateMs.begin(), updateMs.end());
    rec["update_ms_per_patch"] = patchesChanged ? 1e3 * patchSeconds / patchesChanged : 0.0;
    rec["snapshot_ms"] = std::accumulate(snapshotMs.begin(), snapshotMs.end(), 0.0) / double(snapshotMs.size());
  }
  rec["rebuild_ms"] = 1e3 * check.refreshSeconds;
  rec["drift_max"] = std::max(driftMax, check.drift);
  rec["fill_frames"] = fillFrames;  // before the walk, at its first camera
  rec["fill_s"] = fillSeconds;
  rec["stream_lag_frames"] = lag.maxLag(uint32_t(frames.size()));
  rec["stream_lag_mean"] = lag.count ? lag.sum / lag.count : 0.0;
  rec["stall_frames"] = stalls;
  rec["prepare_ms_max"] = prepareMax;
  addFrameAccuracy(accuracy, "", rec);
  for (json& a : accuracy)
    if (a.contains("images")) rec["images"] = a["images"];
  std::printf("  local N_L=%-5u ops=%-4u gi %7.3f ms (%zu of %zu frames)  update %.0f ms, rebuild %.0f ms, drift %.1e, "
              "lag %u frames, %u stalls",
              lo.streamer.set.budget, ops, rec.value("gi_ms", 0.0), size_t(walkGiFrames), frames.size(),
              rec.value("update_ms", 0.0), rec["rebuild_ms"].get<double>(), rec["drift_max"].get<double>(),
              rec["stream_lag_frames"].get<uint32_t>(), stalls);
  if (rec.contains("ssim")) std::printf("  SSIM min %.4f", rec["ssim"].get<double>());
  std::printf("\n");
  return rec;
}

}  // namespace

void sweepLocal(SceneRun& s, const std::string& name) {
  const std::vector<WalkFrame> frames = walkFrames(s, name);
  const std::vector<json> global = globalAccuracy(s, frames);
  for (uint32_t target : patchTargets(s.o, name))
    for (uint32_t rays : s.o.rays) {
      StoreRun st = openStore(s, target, rays);
      json base;
      base["scene"] = s.label;
      base["resolution"] = {s.extent.width, s.extent.height};
      base["params"] = {{"patches", st.store->patchCount()}, {"target_patches", target}, {"rays_per_patch", rays}};
      base["bake_s"] = st.bake;
      base["patch_samples"] = s.o.patchSamples;
      std::vector<uint32_t> sampled;
      for (uint32_t f = 0; f < frames.size(); ++f)
        if (frames[f].sampled) sampled.push_back(f);
      base["sampled_frames"] = sampled;
      if (!global.empty()) {
        base["global_patches"] = s.o.localGlobalPatches;
        addFrameAccuracy(global, "global_", base);
      }
      for (uint32_t budget : s.o.localPatches)
        for (uint32_t ops : s.o.opsBudgets) s.out["records"].push_back(walkRecord(s, st, frames, budget, ops, base));
      save(s.o, s.out);
    }
}

}  // namespace bounce::bench
