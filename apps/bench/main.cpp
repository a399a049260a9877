// bench: the accuracy-vs-time sweep of bounce's GI methods (issue 3's benchmark, issue 4's
// sweep). For each scene, each patch count and rays-per-patch, each method and its knobs
// (bounces K, compression) it records (../shared/design/bench-records.md): the GPU time per
// frame of the GI passes and of the whole frame, each pass, GI memory, bake time per stage,
// the compressed matrix's error against the uncompressed one, and - against a path-traced
// reference cached on disk - SSIM, PSNR and relative MSE of the full and the indirect-only
// image. It writes JSON, CSV and (with --report) an HTML report. All configurations of one
// scene share one device, one reference and one set of patches per count, so their ratios
// are comparable.
#include <algorithm>
#include <cmath>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <thread>

#include <nlohmann/json.hpp>

#include "apps/bench/accuracy.h"
#include "apps/bench/options.h"
#include "apps/bench/reference_cache.h"
#include "apps/bench/report.h"
#include "apps/common/app_main.h"
#include "apps/common/progress_bar.h"
#include "engine/camera/scene_view.h"
#include "engine/bake/bake.h"
#include "engine/bake/reference.h"
#include "engine/error.h"
#include "engine/image/image_io.h"
#include "engine/metrics/metrics.h"
#include "engine/profile/timing_stats.h"
#include "engine/vk/context.h"
#include "passes/renderer.h"

using namespace bounce;
using namespace bounce::bench;
using json = nlohmann::json;

namespace {

std::atomic<bool> g_interrupted{false};

double seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::filesystem::path scenePath(const std::string& name) {
  if (name == "cornell-box") return scene::builtinCornellBoxPath();
  if (name == "sponza") {
    const std::filesystem::path p = std::filesystem::path(BOUNCE_SOURCE_DIR) / "../shared/content/sponza/Sponza.gltf";
    if (!std::filesystem::exists(p)) throw Error(p.string() + ": Sponza not found (../shared is absent)");
    return p;
  }
  return name;
}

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

// A file-name-safe form of a label.
std::string slug(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '-';
  return s;
}

struct Timing {
  double giMs = 0, frameMs = 0;
  std::map<std::string, double> passMs;
};

// Median GPU times over `frames` frames that all run the GI passes (after 2 warm-up frames).
Timing measure(passes::Renderer& r, const passes::FrameParams& base, VkExtent2D extent, uint32_t frames) {
  passes::FrameParams p = base;
  p.forceGi = true;
  std::vector<profile::FrameTiming> recorded;
  for (uint32_t f = 0; f < frames + 2; ++f) {
    r.renderOffscreen(p, extent, false);
    if (g_interrupted) throw bake::Cancelled();
    if (f < 2) continue;
    profile::FrameTiming t;
    t.frameIndex = f;
    double end = 0;
    for (const fg::PassTiming& pt : r.timings()) {
      t.passes.push_back({pt.name, pt.startMs, pt.durationMs});
      end = std::max(end, pt.startMs + pt.durationMs);
    }
    t.gpuMs = end;
    recorded.push_back(t);
  }
  Timing out;
  std::vector<double> gi;
  for (const profile::FrameTiming& t : recorded) {
    double sum = 0;
    for (const auto& pt : t.passes)
      if (pt.pass.rfind("gi ", 0) == 0) sum += pt.gpuMs;
    gi.push_back(sum);
  }
  out.giMs = profile::computeStats(gi).medianMs;
  out.frameMs = profile::computeFrameStats(recorded).medianMs;
  for (const profile::PassStats& s : profile::computePassStats(recorded)) out.passMs[s.pass] = s.stats.medianMs;
  return out;
}

json timingJson(const Timing& t) {
  json j;
  j["gi_ms"] = t.giMs;
  j["frame_ms"] = t.frameMs;
  j["pass_ms"] = t.passMs;
  return j;
}

double lum(const glm::vec3& v) { return 0.2126 * v.r + 0.7152 * v.g + 0.0722 * v.b; }

// Area-weighted sum |lum(H - H*)| / sum |lum H*| over patches: the error of the indirect light
// as the image sees it (bright, large patches count more).
double energyError(const std::vector<glm::vec3>& h, const std::vector<glm::vec3>& exact, const bake::PatchSet& p) {
  double num = 0, den = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    num += p.patches[i].area * std::abs(lum(h[i] - exact[i]));
    den += p.patches[i].area * std::abs(lum(exact[i]));
  }
  return den > 0 ? num / den : 0.0;
}

// Per-patch relative error |lum(H - H*)| / lum H*, mean and max over patches; receivers below
// 1 % of the mean are measured against 1 % of the mean (as bake::measureCompressionError).
std::pair<double, double> patchError(const std::vector<glm::vec3>& h, const std::vector<glm::vec3>& exact) {
  double mean = 0;
  for (const glm::vec3& e : exact) mean += std::abs(lum(e));
  mean /= std::max<size_t>(exact.size(), 1);
  double sum = 0, worst = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    const double e = std::abs(lum(h[i] - exact[i])) / std::max(std::abs(lum(exact[i])), 0.01 * mean + 1e-30);
    sum += e, worst = std::max(worst, e);
  }
  return {sum / std::max<size_t>(h.size(), 1), worst};
}

// The scene's lights moved by t in [-1, 1]: positional lights shifted along x by t * 15 % of
// the bounds' width (the Cornell Box's light stays in the ceiling), directional lights turned
// by t * 20 degrees about the vertical. t = 0 is the scene's own lighting.
std::vector<scene::Light> movedLights(const std::vector<scene::Light>& base, const scene::Bounds& bounds, double t) {
  std::vector<scene::Light> out = base;
  const float angle = float(t) * glm::radians(20.0f), c = std::cos(angle), sn = std::sin(angle);
  for (scene::Light& l : out) {
    if (l.type == scene::LightType::Directional) {
      const glm::vec3 d = l.direction;
      l.direction = glm::normalize(glm::vec3(c * d.x + sn * d.z, d.y, -sn * d.x + c * d.z));
    } else {
      l.position.x += float(t) * 0.15f * bounds.size().x;
    }
  }
  return out;
}

// Everything the sweep of one scene shares.
struct SceneRun {
  const Options& o;
  std::string label;  // the record's "scene"
  scene::Scene source;
  VkExtent2D extent{};
  passes::FrameParams frame;
  const colour::DisplayTransform display{"Standard"};
  bool accuracy = false;
  FrameSet reference;
  std::filesystem::path imageDir;  // report/<scene>/ when a report is written
};

void savePng(const std::filesystem::path& p, const image::ImageRGBA8& img) {
  std::filesystem::create_directories(p.parent_path());
  image::writePng(p, img);
}

// Accuracy fields (and, with a report, the images) of the renderer's current frame.
void addAccuracy(SceneRun& s, passes::Renderer& r, const FrameSet& direct, json& rec) {
  if (!s.accuracy) return;
  FrameSet ours;
  ours.full = r.renderOffscreen(s.frame, s.extent, true).hdr;
  ours.direct = direct.direct;
  ours.indirect = indirectOf(ours.full, ours.direct);
  rec.update(accuracyFields(ours, s.reference, s.display));
  if (s.imageDir.empty()) return;
  const std::string id = slug(recordLabel(rec));
  const std::string dir = s.imageDir.filename().string();
  savePng(s.imageDir / (id + ".png"), displayImage(ours.full, s.display));
  savePng(s.imageDir / (id + "_indirect.png"), displayImage(ours.indirect, s.display));
  savePng(s.imageDir / (id + "_error.png"), metrics::relativeErrorImage(ours.full, s.reference.full, 0.5));
  savePng(s.imageDir / (id + "_error_indirect.png"),
           metrics::relativeErrorImage(ours.indirect, s.reference.indirect, 0.5));
  rec["images"] = {{"full", dir + "/" + id + ".png"}, {"indirect", dir + "/" + id + "_indirect.png"},
                   {"error", dir + "/" + id + "_error.png"}, {"error_indirect", dir + "/" + id + "_error_indirect.png"}};
}

// Marks the Pareto front and writes JSON, CSV and the report: after every patch count, so an
// interrupted sweep keeps what it measured.
void save(const Options& o, json& out) {
  markPareto(out);
  {
    std::ofstream f(o.jsonPath);
    if (!f) throw Error(o.jsonPath + ": cannot write");
    f << out.dump(2) << "\n";
  }
  writeCsv(o.csvPath, out);
  if (!o.reportDir.empty()) writeHtml(o.reportDir, out);
}

// The temporal method (issue 5) on the block16 matrix `b.matrix` whose exact gather at the
// scene's lights is `exact`: for each Q and w, the GI time per frame in its steady state
// (forceGi: it keeps blending with a = 1 - w), accuracy after it settled, and over frames at
// 64x64 (per-patch H does not depend on the image size): flicker under static light, the lag
// after a light jump, the error along a smoothly moving light.
void sweepTemporal(const vk::Context& ctx, SceneRun& s, const scene::Scene& render, bake::Bake& b,
                   const std::vector<glm::vec3>& exact, const FrameSet& direct, json base, json& out,
                   const bake::Progress& progress, cli::ProgressBar& bar) {
  double t0 = seconds();
  b.aliasTables = bake::buildRowAliasTables(b.matrix, s.o.jobs, progress);
  const double tableSeconds = seconds() - t0;
  bar.finish();
  const VkExtent2D small{64, 64};
  const scene::Bounds& bounds = s.source.bounds;
  // Exact gathers at other lights come from the multi-bounce renderer of the same matrix.
  passes::Renderer exactRenderer(ctx, render, {}, &b);
  auto exactAt = [&](const std::vector<scene::Light>& lights) {
    passes::FrameParams f = s.frame;
    f.lights = lights;
    exactRenderer.renderOffscreen(f, small, false);
    return exactRenderer.radiosity()->readIrradiance();
  };
  const std::vector<scene::Light> jumped = movedLights(s.frame.lights, bounds, 1.0);
  const std::vector<glm::vec3> exactJumped = exactAt(jumped);
  constexpr uint32_t kMovingFrames = 32;
  std::vector<std::vector<glm::vec3>> exactMoving;
  for (uint32_t f = 0; f < kMovingFrames; ++f)
    exactMoving.push_back(exactAt(movedLights(s.frame.lights, bounds, std::sin(2.0 * M_PI * f / 128.0))));

  for (float w : s.o.blends)
    for (uint32_t q : s.o.samples) {
      if (g_interrupted) throw bake::Cancelled();
      passes::RendererSettings settings;
      settings.gi.method = passes::GiMethod::Temporal;
      settings.gi.temporal.samples = q;
      settings.gi.temporal.blend = w;
      passes::Renderer r(ctx, render, settings, &b);
      passes::RadiosityPasses& gi = *r.radiosity();
      const Timing t = measure(r, s.frame, s.extent, s.o.frames);
      json rec = base;
      rec["method"] = "temporal";
      rec["params"]["Q"] = q;
      rec["params"]["w"] = w;
      rec.update(timingJson(t));
      rec["gi_bytes"] = gi.bytes();
      rec["alias_table_bytes"] = gi.temporal()->tableBytes();
      rec["matrix_bytes"] = bake::storedBytes(b.matrix, b.formFactors);
      rec["bake_s"]["alias tables"] = tableSeconds;
      rec["settle_frames"] = gi.settleFrames();
      // Steady state at the scene's lights (the measured frames kept blending with a = 1 - w).
      const std::vector<glm::vec3> h = gi.readIrradiance();
      const auto [mean, worst] = patchError(h, exact);
      rec["rel_error_mean"] = mean;
      rec["rel_error_max"] = worst;
      rec["rel_error_energy"] = energyError(h, exact, b.patches);
      addAccuracy(s, r, direct, rec);
      // Forced flicker: 8 more frames that keep blending (an engine that never stops the pass);
      // mean over frames of sum |lum(H_t - H_t-1)| / sum lum H_t-1 (area-weighted).
      passes::FrameParams f = s.frame;
      f.forceGi = true;
      std::vector<glm::vec3> previous = h;
      double forced = 0;
      for (int k = 0; k < 8; ++k) {
        r.renderOffscreen(f, small, false);
        const std::vector<glm::vec3> now = gi.readIrradiance();
        forced += energyError(now, previous, b.patches) / 8;
        previous = now;
      }
      rec["flicker_forced"] = forced;
      // Lag: the lights jump; frames as a user runs them (the pass runs while it settles, then
      // stops). The same frames give the frame-to-frame change while it settles and after
      // (flicker: static light, as the user sees it).
      f.forceGi = false;
      f.lights = jumped;
      const uint32_t settle = gi.settleFrames(), lagCount = std::max(16u, settle + 8);
      std::vector<double> lag;
      double settling = 0, flicker = 0;
      for (uint32_t k = 0; k < lagCount; ++k) {
        r.renderOffscreen(f, small, false);
        const std::vector<glm::vec3> now = gi.readIrradiance();
        lag.push_back(energyError(now, exactJumped, b.patches));
        const double change = energyError(now, previous, b.patches);  // against the frame before
        if (k >= 1 && k < settle) settling += change / std::max(1u, settle - 1);
        if (k >= settle) flicker += change / (lagCount - settle);
        previous = now;
      }
      rec["flicker"] = flicker;
      rec["settling_change"] = settling;
      f.forceGi = true;  // its steady-state error at the new lights: the mean of 8 blended frames
      double steady = 0;
      for (int k = 0; k < 8; ++k) {
        r.renderOffscreen(f, small, false);
        steady += energyError(gi.readIrradiance(), exactJumped, b.patches) / 8;
      }
      uint32_t lagFrames = 0;
      while (lagFrames < lag.size() && lag[lagFrames] > 2 * steady) ++lagFrames;  // size(): never
      rec["lag_frames"] = lagFrames + 1;  // the jump's own frame is frame 1
      rec["lag_error"] = lag;             // per frame after the jump
      rec["steady_error"] = steady;
      // A smoothly moving light: the error of every frame against that frame's exact gather.
      f.forceGi = false;
      double moving = 0, movingMax = 0;
      for (uint32_t k = 0; k < kMovingFrames; ++k) {
        f.lights = movedLights(s.frame.lights, bounds, std::sin(2.0 * M_PI * k / 128.0));
        r.renderOffscreen(f, small, false);
        const double e = energyError(gi.readIrradiance(), exactMoving[k], b.patches);
        if (k >= 4) moving += e / (kMovingFrames - 4), movingMax = std::max(movingMax, e);
      }
      rec["moving_error"] = moving;
      rec["moving_error_max"] = movingMax;
      std::printf("  temporal    Q=%-3u w=%.3g    gi %7.3f ms  frame %7.3f ms", q, w, t.giMs, t.frameMs);
      if (rec.contains("ssim"))
        std::printf("  SSIM %.4f  indirect %.4f", rec["ssim"].get<double>(), rec["ssim_indirect"].get<double>());
      std::printf("  lag %u  flicker %.2f%% (forced %.2f%%)  error %.2f%% (moving %.2f%%)\n", lagFrames + 1,
                  100 * flicker, 100 * forced, 100 * steady, 100 * moving);
      out["records"].push_back(rec);
    }
}

// The gather passes of a record alone, ms per frame: gi gather (multi-bounce), gi bounce 1..K
// (iterative) or gi temporal prep + gi temporal, and gi first bounce where the matrix leaves it
// out; inject and spread are the same for every method.
double gatherPassMs(const json& rec) {
  double ms = 0;
  for (const auto& [pass, v] : rec["pass_ms"].items())
    if (pass.rfind("gi gather", 0) == 0 || pass.rfind("gi bounce", 0) == 0 || pass.rfind("gi temporal", 0) == 0 ||
        pass == "gi first bounce")
      ms += v.get<double>();
  return ms;
}

void sweepScene(const vk::Context& ctx, const Options& o, const std::string& name, json& out,
                cli::ProgressBar& bar, const bake::Progress& progress) {
  const std::filesystem::path path = scenePath(name);
  const bool cornell = name == "cornell-box", sponza = name == "sponza";
  SceneRun s{o, cornell ? "cornell-box" : sponza ? "sponza" : path.string(), scene::loadScene(path)};
  s.extent = {o.width ? o.width : (cornell ? 512u : 1280u), o.height ? o.height : (cornell ? 512u : 720u)};
  s.frame.camera = camera::initialCamera(s.source);
  s.frame.lights = camera::initialLights(s.source);
  s.accuracy = o.accuracy;
  if (!o.reportDir.empty()) s.imageDir = std::filesystem::path(o.reportDir) / slug(s.label);

  const uint64_t sceneHash = scene::hashScene(s.source);  // the reference's key and the bakes'
  if (s.accuracy) {
    ReferenceRequest req{&s.source, sceneHash, s.frame.camera, s.frame.lights};
    req.settings.width = s.extent.width;
    req.settings.height = s.extent.height;
    req.settings.spp = referenceSpp(o, name);
    req.settings.jobs = o.jobs;
    std::string log;
    const pathtrace::ProgressFn ptProgress = [&bar](const pathtrace::PathTraceProgress& p) {
      bar.report("reference", double(p.samplesDone) / p.samplesTotal);
    };
    const ReferenceImages ref = loadOrRenderReference(o.referenceCache, req, ptProgress, &g_interrupted, &log);
    bar.finish();
    std::printf("%s: reference %s\n", s.label.c_str(), log.c_str());
    s.reference = {ref.full, ref.direct, ref.indirect};
    json rj = {{"spp", ref.spp}, {"width", s.extent.width}, {"height", s.extent.height}, {"cached", ref.cached},
               {"rendered_spp", ref.renderedSpp}, {"render_s", ref.seconds}, {"cache", ref.dir.string()}};
    // The noise floor: SSIM of the even-sample half against the odd-sample half (each spp / 2).
    rj["half_spp"] = ref.halfSpp[0];
    rj["self_ssim_half"] =
        metrics::ssimDisplay(displayImage(ref.halves[0], s.display), displayImage(ref.halves[1], s.display)).mean;
    std::printf("%s: reference halves (%u spp each) agree to SSIM %.3f\n", s.label.c_str(), ref.halfSpp[0],
                rj["self_ssim_half"].get<double>());
    if (!s.imageDir.empty()) {
      const std::string dir = s.imageDir.filename().string();
      savePng(s.imageDir / "reference.png", displayImage(ref.full, s.display));
      savePng(s.imageDir / "reference_indirect.png", displayImage(ref.indirect, s.display));
      savePng(s.imageDir / "reference_direct.png", displayImage(ref.direct, s.display));
      rj["images"] = {{"full", dir + "/reference.png"}, {"indirect", dir + "/reference_indirect.png"},
                      {"direct", dir + "/reference_direct.png"}};
    }
    out["references"][s.label] = rj;
  }

  for (uint32_t target : patchTargets(o, name)) {
    std::printf("%s: %u patches target\n", s.label.c_str(), target);
    double t0 = seconds();
    const float size = bake::patchSizeForCount(s.source, target);
    const scene::Scene render = bake::refineScene(s.source, size, progress);
    bake::PatchOptions patchOptions;
    patchOptions.targetCount = target;
    patchOptions.samplesPerPatch = o.patchSamples;
    const bake::PatchSet patches = bake::buildPatches(render, size, patchOptions, progress);
    const double patchSeconds = seconds() - t0;
    const uint32_t n = uint32_t(patches.size());
    std::vector<glm::vec3> albedo;
    for (const bake::Patch& p : patches.patches) albedo.push_back(p.albedo);

    // The engine's direct-only frame of this render mesh (no bake: no GI), shared by every
    // configuration's indirect-only image.
    FrameSet direct;
    if (s.accuracy) {
      passes::Renderer plain(ctx, render);
      passes::FrameParams f = s.frame;
      f.indirect = false;
      direct.direct = plain.renderOffscreen(f, s.extent, true).hdr;
    }

    // The uncompressed light H = T x of the largest K per ray count (the scene's B0, a random
    // B0): after the ray counts, each is compared with the largest one's (form_factor_noise).
    std::map<uint32_t, std::array<std::vector<glm::dvec3>, 2>> lightByRays;
    const int largestK = *std::max_element(o.bounces.begin(), o.bounces.end(), [](int a, int c) {
      return (a < 0 ? 1000 : a) < (c < 0 ? 1000 : c);
    });
    for (uint32_t rays : o.rays) {
      bake::Bake b;
      b.params.patches = patchOptions;
      b.params.formFactors.raysPerPatch = rays;
      b.params.formFactors.jobs = o.jobs;
      b.sceneHash = sceneHash;
      b.patches = patches;
      t0 = seconds();
      b.formFactors = bake::computeFormFactors(render, b.patches, b.params.formFactors, progress, &b.formFactorStats);
      const double ffSeconds = seconds() - t0;
      bar.finish();
      std::printf("  %u patches (%.2f s), %u rays: form factors %.2f s, %llu non-zeros, row sums %.4f..%.4f, "
                  "reciprocity error %.4f\n",
                  n, patchSeconds, rays, ffSeconds, (unsigned long long)b.formFactors.nonZeros(),
                  b.formFactorStats.rowSumMin, b.formFactorStats.rowSumMax, b.formFactorStats.reciprocityError);

      json base;
      base["scene"] = s.label;
      base["resolution"] = {s.extent.width, s.extent.height};
      base["frames"] = o.frames;
      base["patch_samples"] = o.patchSamples;  // light-injection (and sender) samples per patch
      std::vector<glm::vec3> b0;  // the scene's primary radiosity, from the first GPU run
      // The random B0 of the compression error and the form-factor noise (the same for every ray count).
      std::vector<glm::vec3> random(n);
      {
        std::mt19937 rng(7);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        for (glm::vec3& v : random) v = {u(rng), u(rng), u(rng)};
      }
      // What the temporal method samples: the block16 matrix of the largest K (inf first), and
      // its exact gather at the scene's lights.
      const int temporalK = largestK;
      bake::CompressedMatrix temporalMatrix;
      std::vector<glm::vec3> temporalExact;
      // GI passes; gather passes alone (iterative: the dense F, sparse: its non-zeros)
      std::map<int, double> mbMs, iterMs, sparseMs, mbGatherMs, iterGatherMs, sparseGatherMs;
      double temporalMs = 0, temporalGatherMs = 0, temporalGatherRatio = 0;
      double denseBytes = 0, compressedBytes = 0, errMean = 0, errMax = 0, errEnergy = 0, errMeanLit = 0;
      bake::SparseMatrix senderFormFactors;  // computed where a format first needs it
      double senderSeconds = 0;
      for (int K : o.bounces) {
        if (g_interrupted) throw bake::Cancelled();
        bake::TransportStats ts;
        std::vector<bake::DenseRGB> T = bake::transportMatrices(b.formFactors, albedo, {K}, o.jobs, progress, &ts);
        bar.finish();
        std::vector<bake::Compression> compressions = wants(o, "multibounce") ? o.compressions
                                                                                : std::vector<bake::Compression>{};
        const bool forTemporal = wants(o, "temporal") && K == temporalK;
        if (forTemporal && std::find(compressions.begin(), compressions.end(), bake::Compression::Block16) ==
                               compressions.end())
          compressions.push_back(bake::Compression::Block16);  // measured, even if not asked for
        struct Format {
          bake::Compression c;
          float dropBudget;
          bake::FirstBounce firstBounce;
          bool senderSamples;
        };
        std::vector<Format> formats;
        for (bake::Compression c : compressions)
          if (c == bake::Compression::None) formats.push_back({c, 0.0f, bake::FirstBounce::InMatrix, false});
          else
            for (float d : o.dropBudgets)
              for (bake::FirstBounce f : o.firstBounces)
                for (bool sv : o.senderSamples) formats.push_back({c, d, f, sv});
        for (const auto& [c, dropBudget, firstBounce, senderSamples] : formats) {
          // The first drop budget's, first-bounce mode's and sender setting's records feed the
          // summaries, the temporal method and the vertex gather.
          const bool first = c == bake::Compression::None ||
                             (dropBudget == o.dropBudgets.front() && firstBounce == o.firstBounces.front() &&
                              senderSamples == o.senderSamples.front());
          b.params.bounces = K;
          b.params.compression = c;
          b.params.dropBudget = dropBudget;
          b.params.firstBounce = c == bake::Compression::None ? bake::FirstBounce::Auto : firstBounce;
          double compressSeconds = 0;
          if (c != bake::Compression::None) {
            t0 = seconds();
            const uint32_t blockSize = c == bake::Compression::Block8 ? 8 : 16;
            const bool separate = bake::separatesFirstBounce(firstBounce, K, b.formFactors, T[0], blockSize);
            if (!separate && senderSamples != o.senderSamples.front()) continue;  // the same record again
            if (separate) {
              bake::DenseRGB rest = T[0];  // T stays for the other formats and the error measures
              b.matrix = bake::compressWithoutFirstBounce(rest, b.formFactors, blockSize, o.jobs, dropBudget);
            } else {
              b.matrix = bake::compressMatrix(T[0], blockSize, o.jobs, dropBudget);
            }
            compressSeconds = seconds() - t0;
            b.dense = {};
            b.params.senderSamples = senderSamples;
            b.senderFormFactors = {};
            if (separate && senderSamples) {
              if (senderFormFactors.rowStart.empty()) {  // once per patch set and ray count
                t0 = seconds();
                senderFormFactors = bake::computeSenderSampleFormFactors(render, b.patches, b.params.formFactors, progress);
                senderSeconds = seconds() - t0;
                bar.finish();
              }
              b.senderFormFactors = senderFormFactors;
            }
          } else {
            b.dense = T[0];
            b.matrix = {};
          }
          passes::Renderer r(ctx, render, {}, &b);
          if (b0.empty()) {
            r.renderOffscreen(s.frame, s.extent, false);
            b0 = r.radiosity()->readPrimary();
            measure(r, s.frame, s.extent, o.frames);  // warm-up (shader compilation, caches), not recorded
          }
          const Timing t = measure(r, s.frame, s.extent, o.frames);
          json rec = base;
          rec["method"] = "multibounce";
          rec["params"] = {{"patches", n}, {"target_patches", target}, {"rays_per_patch", rays},
                           {"bounces", K < 0 ? json("inf") : json(K)}, {"compression", bake::compressionName(c)}};
          rec.update(timingJson(t));
          rec["gi_bytes"] = r.radiosity()->bytes();
          rec["bake_s"] = {{"patches", patchSeconds}, {"form factors", ffSeconds}, {"transport", ts.seconds}};
          rec["matrix_bytes_dense_rgb_fp32"] = T[0].bytes();
          if (c != bake::Compression::None) {
            rec["params"]["drop_budget"] = dropBudget;
            rec["params"]["first_bounce"] = bake::firstBounceName(firstBounce);
            rec["first_bounce_separate"] = b.matrix.firstBounceSeparate;
            if (b.matrix.firstBounceSeparate) {
              rec["params"]["sender_samples"] = senderSamples;
              if (senderSamples) {
                rec["sender_form_factor_entries"] = b.senderFormFactors.nonZeros();
                rec["bake_s"]["sender samples"] = senderSeconds;
              }
            }
            rec["matrix_blocks"] = b.matrix.blockCount();
            rec["matrix_blocks_full"] = uint64_t(b.matrix.blockRows) * b.matrix.blockRows;
            rec["bake_s"]["compression"] = compressSeconds;
            // Per input - the scene's B0 (sunlight leaves many patches dark) and random - and both.
            const bake::CompressionError es = bake::measureCompressionError(b.matrix, T[0], {b0}, &b.formFactors);
            const bake::CompressionError er =
                bake::measureCompressionError(b.matrix, T[0], {random}, &b.formFactors);
            const bake::CompressionError e = bake::mergeCompressionErrors({es, er});
            rec["rel_error_mean"] = e.mean;
            rec["rel_error_max"] = e.max;
            rec["rel_error_energy"] = e.energy;  // sum |error| / sum |exact| over patches
            rec["rel_error_mean_lit"] = e.meanLit;  // patches with at least 1 % of the mean light
            rec["rel_error_lit_share"] = e.litShare;
            auto fields = [](const bake::CompressionError& x) {
              return json{{"mean", x.mean}, {"max", x.max}, {"energy", x.energy}, {"mean_lit", x.meanLit}};
            };
            rec["rel_error_scene"] = fields(es);
            rec["rel_error_random"] = fields(er);
            // With the first bounce outside, F's entries beside the blocks are part of its cost.
            rec["matrix_bytes"] = bake::storedBytes(b.matrix, b.formFactors);
            if (K == bake::kInfiniteBounces && c == bake::Compression::Block16 && first) {
              denseBytes = double(T[0].bytes()), compressedBytes = rec["matrix_bytes"].get<double>();
              errMean = e.mean, errMax = e.max, errEnergy = e.energy, errMeanLit = e.meanLit;
            }
            if (c == bake::Compression::Block16 && first) mbMs[K] = t.giMs, mbGatherMs[K] = gatherPassMs(rec);
          } else {
            rec["matrix_bytes"] = T[0].bytes();
          }
          addAccuracy(s, r, direct, rec);
          if (forTemporal && c == bake::Compression::Block16 && first) {
            temporalMatrix = b.matrix;
            temporalExact = r.radiosity()->readIrradiance();
          }
          std::printf("  multibounce K=%-3s %-7s", bake::bouncesName(K).c_str(), bake::compressionName(c).c_str());
          if (c != bake::Compression::None)
            std::printf(" drop %.4g (%.1f %% of blocks)%s", dropBudget,
                        100.0 * double(b.matrix.blockCount()) / (double(b.matrix.blockRows) * b.matrix.blockRows),
                        !b.matrix.firstBounceSeparate ? "" : b.senderFormFactors.rowStart.empty() ? " + F" : " + F samples");
          std::printf(" gi %7.3f ms  frame %7.3f ms", t.giMs, t.frameMs);
          if (rec.contains("ssim"))
            std::printf("  SSIM %.4f  indirect %.4f", rec["ssim"].get<double>(), rec["ssim_indirect"].get<double>());
          std::printf("\n");
          out["records"].push_back(rec);
          // The same matrix with the vertex gather (block16, the largest K only).
          if (K != temporalK || c != bake::Compression::Block16 || !first) continue;
          for (uint32_t vg : o.vertexGather) {
            if (vg == 0) continue;
            if (g_interrupted) throw bake::Cancelled();
            b.params.vertexGather.rays = vg;
            b.params.vertexGather.seed = b.params.formFactors.seed;
            b.params.vertexGather.jobs = o.jobs;
            t0 = seconds();
            b.vertexGather = bake::computeVertexGather(render, b.patches, b.params.vertexGather, progress);
            const double vgSeconds = seconds() - t0;
            bar.finish();
            passes::Renderer rv(ctx, render, {}, &b);
            const Timing tv = measure(rv, s.frame, s.extent, o.frames);
            json vrec = rec;  // its timing, bytes and accuracy fields are replaced below
            vrec["params"]["vertex_gather_rays"] = vg;
            vrec.update(timingJson(tv));
            vrec["gi_bytes"] = rv.radiosity()->bytes();
            vrec["bake_s"]["vertex gather"] = vgSeconds;
            vrec["vertex_gather_entries"] = b.vertexGather.value.size();
            addAccuracy(s, rv, direct, vrec);
            std::printf("  multibounce K=%-3s %-7s vertex gather %u rays: gi %7.3f ms  frame %7.3f ms",
                        bake::bouncesName(K).c_str(), bake::compressionName(c).c_str(), vg, tv.giMs, tv.frameMs);
            if (vrec.contains("ssim"))
              std::printf("  SSIM %.4f  indirect %.4f", vrec["ssim"].get<double>(), vrec["ssim_indirect"].get<double>());
            std::printf("\n");
            out["records"].push_back(vrec);
            b.vertexGather = {};
            b.params.vertexGather = {};
          }
        }
        if (K == temporalK && !b0.empty())
          lightByRays[rays] = {bake::multiply(T[0], b0), bake::multiply(T[0], random)};
        // The classic gather: K products with the dense F per frame, or with F's non-zeros alone.
        for (const bool sparse : {false, true}) {
          const char* method = sparse ? "iterative-sparse" : "iterative";
          if (K <= 0 || !wants(o, method)) continue;
          passes::RendererSettings settings;
          settings.gi.method = passes::GiMethod::Iterative;
          settings.gi.iterativeBounces = K;
          settings.gi.iterativeSparse = sparse;
          passes::Renderer r(ctx, render, settings, &b);
          const Timing t = measure(r, s.frame, s.extent, o.frames);
          json rec = base;
          rec["method"] = method;
          rec["params"] = {{"patches", n}, {"target_patches", target}, {"rays_per_patch", rays}, {"bounces", K}};
          rec.update(timingJson(t));
          rec["gi_bytes"] = r.radiosity()->bytes();
          rec["bake_s"] = {{"patches", patchSeconds}, {"form factors", ffSeconds}};
          if (sparse) rec["form_factor_entries"] = b.formFactors.nonZeros();
          addAccuracy(s, r, direct, rec);
          (sparse ? sparseMs : iterMs)[K] = t.giMs;
          (sparse ? sparseGatherMs : iterGatherMs)[K] = gatherPassMs(rec);
          std::printf("  %-16s K=%-3d    gi %7.3f ms  frame %7.3f ms", method, K, t.giMs, t.frameMs);
          if (rec.contains("ssim"))
            std::printf("  SSIM %.4f  indirect %.4f", rec["ssim"].get<double>(), rec["ssim_indirect"].get<double>());
          std::printf("\n");
          out["records"].push_back(rec);
        }
      }
      if (!temporalExact.empty()) {
        b.params.bounces = temporalK;
        b.params.compression = bake::Compression::Block16;
        b.matrix = std::move(temporalMatrix);
        b.dense = {};
        json tb = base;
        tb["params"] = {{"patches", n}, {"target_patches", target}, {"rays_per_patch", rays},
                        {"bounces", temporalK < 0 ? json("inf") : json(temporalK)}, {"compression", "block16"}};
        tb["bake_s"] = {{"patches", patchSeconds}, {"form factors", ffSeconds}};
        sweepTemporal(ctx, s, render, b, temporalExact, direct, tb, out, progress, bar);
        double gather = 0;
        for (const json& r : out["records"])
          if (r["scene"] == s.label && r["params"]["patches"] == n && r["params"]["rays_per_patch"] == rays) {
            if (r["method"] == "multibounce" && r["params"]["compression"] == "block16" &&
                r["params"]["bounces"] == (temporalK < 0 ? json("inf") : json(temporalK)))
              gather = gatherPassMs(r);
            if (r["method"] == "temporal" && r["params"]["Q"] == 32 && r["params"]["w"] == s.o.blends.front()) {
              temporalMs = r["gi_ms"].get<double>();
              temporalGatherMs = gatherPassMs(r);
            }
          }
        if (temporalGatherMs > 0) temporalGatherRatio = gather / temporalGatherMs;
      }
      json sum;
      sum["scene"] = s.label;
      sum["patches"] = n;
      sum["rays_per_patch"] = rays;
      if (mbMs.count(1) && mbMs.count(8)) sum["multibounce_k8_over_k1"] = mbMs[8] / mbMs[1];
      if (mbMs.count(2) && mbMs.count(8)) sum["multibounce_k8_over_k2"] = mbMs[8] / mbMs[2];
      if (mbMs.count(3) && iterMs.count(3)) sum["iterative_k3_over_multibounce_k3"] = iterMs[3] / mbMs[3];
      // The gathers alone: K x gi bounce against gi gather (inject and spread are the same passes).
      if (mbGatherMs.count(3) && iterGatherMs.count(3) && mbGatherMs[3] > 0)
        sum["iterative_gather_k3_over_multibounce_gather_k3"] = iterGatherMs[3] / mbGatherMs[3];
      if (mbMs.count(3) && sparseMs.count(3)) sum["iterative_sparse_k3_over_multibounce_k3"] = sparseMs[3] / mbMs[3];
      if (mbGatherMs.count(3) && sparseGatherMs.count(3) && mbGatherMs[3] > 0)
        sum["iterative_sparse_gather_k3_over_multibounce_gather_k3"] = sparseGatherMs[3] / mbGatherMs[3];
      if (mbGatherMs.count(1) && mbGatherMs.count(8) && mbGatherMs[1] > 0)
        sum["multibounce_gather_k8_over_k1"] = mbGatherMs[8] / mbGatherMs[1];
      if (temporalMs > 0 && mbMs.count(temporalK)) sum["multibounce_over_temporal_q32"] = mbMs[temporalK] / temporalMs;
      // gi gather over gi temporal prep + gi temporal, at Q = 32 (issue 5's target)
      if (temporalGatherRatio > 0) sum["gather_over_temporal_q32"] = temporalGatherRatio;
      if (compressedBytes > 0) {
        sum["compression_ratio_inf"] = denseBytes / compressedBytes;
        sum["compressed_rel_error_mean_inf"] = errMean;
        sum["compressed_rel_error_max_inf"] = errMax;
        sum["compressed_rel_error_energy_inf"] = errEnergy;
        sum["compressed_rel_error_mean_lit_inf"] = errMeanLit;
      }
      std::printf("  summary: %s\n", sum.dump().c_str());
      out["summary"].push_back(sum);
      save(o, out);
    }
    // The form factors' Monte Carlo noise: the uncompressed light of each ray count against
    // the largest ray count's (itself noisy, less so), per patch as the compression error.
    if (lightByRays.size() > 1) {
      const auto& [maxRays, best] = *lightByRays.rbegin();
      for (const auto& [rays, light] : lightByRays) {
        if (rays == maxRays) continue;
        const bake::CompressionError es = bake::compareLight(light[0], best[0]);
        const bake::CompressionError er = bake::compareLight(light[1], best[1]);
        json rec = {{"scene", s.label}, {"patches", n}, {"rays_per_patch", rays}, {"against_rays", maxRays},
                    {"bounces", largestK < 0 ? json("inf") : json(largestK)}};
        rec["scene_light"] = {{"mean", es.mean}, {"mean_lit", es.meanLit}, {"energy", es.energy}};
        rec["random_light"] = {{"mean", er.mean}, {"mean_lit", er.meanLit}, {"energy", er.energy}};
        std::printf("  form-factor noise, %u rays against %u: scene light %.2f %% per patch (lit %.2f %%, "
                    "light-weighted %.2f %%), random B0 %.2f %%\n",
                    rays, maxRays, 100 * es.mean, 100 * es.meanLit, 100 * es.energy, 100 * er.mean);
        out["form_factor_noise"].push_back(rec);
      }
      save(o, out);
    }
  }
}

int run(const Options& o) {
  vk::ContextOptions copts;
  vk::Context ctx(copts);
  std::printf("device: %s\n", ctx.deviceDescription().c_str());
  json out;
  out["bounce_version"] = bounceVersion();
  out["device"] = ctx.deviceDescription();
  out["cpu"] = cpuName();
  out["records"] = json::array();
  out["summary"] = json::array();
  out["references"] = json::object();
  out["form_factor_noise"] = json::array();

  cli::ProgressBar bar(stderr);  // stages report from worker threads: the bar is thread-safe
  bake::Progress progress;
  progress.report = [&bar](const std::string& stage, double f) { bar.report(stage, f); };
  progress.cancel = &g_interrupted;
  for (const std::string& name : o.scenes) sweepScene(ctx, o, name, out, bar, progress);
  save(o, out);
  std::printf("wrote %s and %s", o.jsonPath.c_str(), o.csvPath.c_str());
  if (!o.reportDir.empty()) std::printf(" and %s/index.html", o.reportDir.c_str());
  std::printf("\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a sweep's log shows each record as it is measured
  std::signal(SIGINT, [](int) { g_interrupted = true; });
  const cli::App app{"bench", usage(), "\nbench: interrupted (records measured so far are in the JSON file)"};
  return cli::appMain(app, argc, argv, parseOptions, run);
}
