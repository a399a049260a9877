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
#include "apps/common/progress_bar.h"
#include "engine/bake/bake.h"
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

void sweepScene(const vk::Context& ctx, const Options& o, const std::string& name, json& out,
                cli::ProgressBar& bar, const bake::Progress& progress) {
  const std::filesystem::path path = scenePath(name);
  const bool cornell = name == "cornell-box", sponza = name == "sponza";
  SceneRun s{o, cornell ? "cornell-box" : sponza ? "sponza" : path.string(), scene::loadScene(path)};
  s.extent = {o.width ? o.width : (cornell ? 512u : 1280u), o.height ? o.height : (cornell ? 512u : 720u)};
  s.frame.camera = passes::initialCamera(s.source);
  s.frame.lights = passes::initialLights(s.source);
  s.accuracy = o.accuracy;
  if (!o.reportDir.empty()) s.imageDir = std::filesystem::path(o.reportDir) / slug(s.label);

  if (s.accuracy) {
    ReferenceRequest req{&s.source, s.frame.camera, s.frame.lights};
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
               {"render_s", ref.seconds}, {"cache", ref.dir.string()}};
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

  const uint64_t sceneHash = scene::hashScene(s.source);
  for (uint32_t target : patchTargets(o, name)) {
    std::printf("%s: %u patches target\n", s.label.c_str(), target);
    double t0 = seconds();
    const float size = bake::patchSizeForCount(s.source, target);
    const scene::Scene render = bake::refineScene(s.source, size, progress);
    bake::PatchOptions patchOptions;
    patchOptions.targetCount = target;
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
      std::vector<glm::vec3> b0;  // the scene's primary radiosity, from the first GPU run
      std::map<int, double> mbMs, iterMs;
      double denseBytes = 0, compressedBytes = 0, errMean = 0, errMax = 0, errEnergy = 0;
      for (int K : o.bounces) {
        if (g_interrupted) throw bake::Cancelled();
        bake::TransportStats ts;
        std::vector<bake::DenseRGB> T = bake::transportMatrices(b.formFactors, albedo, {K}, o.jobs, progress, &ts);
        bar.finish();
        for (bake::Compression c : o.compressions) {
          if (!wants(o, "multibounce")) break;
          b.params.bounces = K;
          b.params.compression = c;
          double compressSeconds = 0;
          if (c != bake::Compression::None) {
            t0 = seconds();
            b.matrix = bake::compressMatrix(T[0], c == bake::Compression::Block8 ? 8 : 16, o.jobs);
            compressSeconds = seconds() - t0;
            b.dense = {};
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
            rec["bake_s"]["compression"] = compressSeconds;
            std::mt19937 rng(7);
            std::uniform_real_distribution<float> u(0.0f, 1.0f);
            std::vector<glm::vec3> random(n);
            for (glm::vec3& v : random) v = {u(rng), u(rng), u(rng)};
            const bake::CompressionError e = bake::measureCompressionError(b.matrix, T[0], {b0, random});
            rec["rel_error_mean"] = e.mean;
            rec["rel_error_max"] = e.max;
            rec["rel_error_energy"] = e.energy;  // sum |error| / sum |exact| over patches
            rec["matrix_bytes"] = b.matrix.bytes();
            if (K == bake::kInfiniteBounces && c == bake::Compression::Block16) {
              denseBytes = double(T[0].bytes()), compressedBytes = double(b.matrix.bytes());
              errMean = e.mean, errMax = e.max, errEnergy = e.energy;
            }
            if (c == bake::Compression::Block16) mbMs[K] = t.giMs;
          } else {
            rec["matrix_bytes"] = T[0].bytes();
          }
          addAccuracy(s, r, direct, rec);
          std::printf("  multibounce K=%-3s %-7s gi %7.3f ms  frame %7.3f ms", bake::bouncesName(K).c_str(),
                      bake::compressionName(c).c_str(), t.giMs, t.frameMs);
          if (rec.contains("ssim"))
            std::printf("  SSIM %.4f  indirect %.4f", rec["ssim"].get<double>(), rec["ssim_indirect"].get<double>());
          std::printf("\n");
          out["records"].push_back(rec);
        }
        if (K > 0 && wants(o, "iterative")) {
          passes::RendererSettings settings;
          settings.gi.method = passes::GiMethod::Iterative;
          settings.gi.iterativeBounces = K;
          passes::Renderer r(ctx, render, settings, &b);
          const Timing t = measure(r, s.frame, s.extent, o.frames);
          json rec = base;
          rec["method"] = "iterative";
          rec["params"] = {{"patches", n}, {"target_patches", target}, {"rays_per_patch", rays}, {"bounces", K}};
          rec.update(timingJson(t));
          rec["gi_bytes"] = r.radiosity()->bytes();
          rec["bake_s"] = {{"patches", patchSeconds}, {"form factors", ffSeconds}};
          addAccuracy(s, r, direct, rec);
          iterMs[K] = t.giMs;
          std::printf("  iterative   K=%-3d         gi %7.3f ms  frame %7.3f ms", K, t.giMs, t.frameMs);
          if (rec.contains("ssim"))
            std::printf("  SSIM %.4f  indirect %.4f", rec["ssim"].get<double>(), rec["ssim_indirect"].get<double>());
          std::printf("\n");
          out["records"].push_back(rec);
        }
      }
      json sum;
      sum["scene"] = s.label;
      sum["patches"] = n;
      sum["rays_per_patch"] = rays;
      if (mbMs.count(1) && mbMs.count(8)) sum["multibounce_k8_over_k1"] = mbMs[8] / mbMs[1];
      if (mbMs.count(2) && mbMs.count(8)) sum["multibounce_k8_over_k2"] = mbMs[8] / mbMs[2];
      if (mbMs.count(3) && iterMs.count(3)) sum["iterative_k3_over_multibounce_k3"] = iterMs[3] / mbMs[3];
      if (compressedBytes > 0) {
        sum["compression_ratio_inf"] = denseBytes / compressedBytes;
        sum["compressed_rel_error_mean_inf"] = errMean;
        sum["compressed_rel_error_max_inf"] = errMax;
        sum["compressed_rel_error_energy_inf"] = errEnergy;
      }
      std::printf("  summary: %s\n", sum.dump().c_str());
      out["summary"].push_back(sum);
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
  std::signal(SIGINT, [](int) { g_interrupted = true; });
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    std::printf("%s", usage());
    return 0;
  }
  try {
    return run(parseOptions(args));
  } catch (const bake::Cancelled&) {
    std::fprintf(stderr, "\nbench: interrupted (records measured so far are in the JSON file)\n");
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench: error: %s\n", e.what());
    return 1;
  }
}
