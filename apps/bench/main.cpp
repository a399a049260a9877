// bench: measures bounce's GI methods on one scene and writes benchmark records
// (../shared/design/bench-records.md): bake time per stage, GPU time per frame of the GI
// passes for the multi-bounce matrix (K = 1, 2, 3, 5, 8, inf; compressed and dense) and for
// the classic iterative gather (K products with F per frame), GPU memory, matrix bytes, and
// the error of the compressed matrix against the uncompressed one. All configurations of a
// run share one device, one scene and one set of patches, so their ratios are comparable.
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

#include "apps/common/cli.h"
#include "apps/common/progress_bar.h"
#include "engine/bake/bake.h"
#include "engine/error.h"
#include "engine/profile/timing_stats.h"
#include "engine/vk/context.h"
#include "passes/renderer.h"

using namespace bounce;
using json = nlohmann::json;

namespace {

std::atomic<bool> g_interrupted{false};

double seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

struct Options {
  std::string scene = "cornell-box";
  std::vector<std::string> methods = {"multibounce", "iterative"};
  std::vector<uint32_t> patches;  // default per scene
  std::vector<int> bounces = {1, 2, 3, 5, 8, bake::kInfiniteBounces};
  uint32_t rays = 1024;
  uint32_t frames = 9;
  uint32_t width = 0, height = 0;
  bool quick = false;
  std::string jsonPath;
  unsigned jobs = 0;
};

const char* kUsage = R"(bench - GI cost, memory and accuracy of bounce's methods on one scene

usage: bench [--scene cornell-box|sponza|PATH] [--methods multibounce,iterative]
             [--patches N,N,...] [--rays N] [--frames N] [--size WxH] [--jobs N] [--quick]
             --json FILE
  --scene     the built-in Cornell Box (default), Crytek Sponza from ../shared, or a glTF file
  --patches   target patch counts (default: Cornell 1024,4096; Sponza 4096,8192; others 2048)
  --quick     one patch count (the first), bounces 1,3,8,inf, 5 frames: a few minutes on 2 cores
)";

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t comma = s.find(',', start);
    out.push_back(s.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

uint32_t positive(const std::string& flag, const std::string& v, uint32_t hi) {
  return cli::number<uint32_t>(flag, v, 1, hi);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw Error(a + ": missing value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::printf("%s", kUsage);
      std::exit(0);
    } else if (a == "--scene") o.scene = value();
    else if (a == "--methods") {
      o.methods = split(value());
      for (const std::string& m : o.methods)
        if (m != "multibounce" && m != "iterative")
          throw Error("--methods: unknown method '" + m + "' (this build has multibounce, iterative)");
    } else if (a == "--patches") {
      o.patches.clear();
      for (const std::string& p : split(value())) o.patches.push_back(positive(a, p, 100000));
    } else if (a == "--rays") o.rays = positive(a, value(), 1u << 20);
    else if (a == "--frames") o.frames = positive(a, value(), 10000);
    else if (a == "--jobs") o.jobs = positive(a, value(), 1024);
    else if (a == "--size") {
      const std::string v = value();
      const size_t x = v.find('x');
      if (x == std::string::npos) throw Error("--size " + v + ": expected WxH");
      o.width = positive(a, v.substr(0, x), 16384);
      o.height = positive(a, v.substr(x + 1), 16384);
    } else if (a == "--quick") o.quick = true;
    else if (a == "--json") o.jsonPath = value();
    else throw Error("unknown option " + a + " (see --help)");
  }
  if (o.jsonPath.empty()) throw Error("--json FILE is required");
  if (o.quick) {
    o.bounces = {1, 3, 8, bake::kInfiniteBounces};
    o.frames = std::min<uint32_t>(o.frames, 5);
  }
  return o;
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
    if (g_interrupted) throw bake::Cancelled();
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

int run(const Options& o) {
  const std::filesystem::path path = scenePath(o.scene);
  const scene::Scene source = scene::loadScene(path);
  const bool cornell = o.scene == "cornell-box", sponza = o.scene == "sponza";
  std::vector<uint32_t> counts = o.patches;
  if (counts.empty()) counts = cornell ? std::vector<uint32_t>{1024, 4096} : sponza ? std::vector<uint32_t>{4096, 8192}
                                                                                    : std::vector<uint32_t>{2048};
  if (o.quick) counts.resize(1);
  const VkExtent2D extent{o.width ? o.width : (cornell ? 512u : 1280u), o.height ? o.height : (cornell ? 512u : 720u)};

  vk::ContextOptions copts;
  vk::Context ctx(copts);
  std::printf("device: %s\n", ctx.deviceDescription().c_str());
  json out;
  out["bounce_version"] = bounceVersion();
  out["device"] = ctx.deviceDescription();
  out["cpu"] = cpuName();
  out["records"] = json::array();
  out["summary"] = json::array();

  cli::ProgressBar bar(stderr);  // stages report from worker threads: the bar is thread-safe
  bake::Progress progress;
  progress.report = [&bar](const std::string& stage, double f) { bar.report(stage, f); };
  progress.cancel = &g_interrupted;

  for (uint32_t target : counts) {
    std::printf("%s: %u patches target\n", o.scene.c_str(), target);
    bake::Bake b;
    b.params.patches.targetCount = target;
    b.params.formFactors.raysPerPatch = o.rays;
    b.params.formFactors.jobs = o.jobs;
    b.sceneHash = scene::hashScene(source);
    double t0 = seconds();
    const float size = bake::patchSizeForCount(source, target);
    const scene::Scene render = bake::refineScene(source, size, progress);
    b.patches = bake::buildPatches(render, size, b.params.patches, progress);
    const double patchSeconds = seconds() - t0;
    t0 = seconds();
    b.formFactors = bake::computeFormFactors(render, b.patches, b.params.formFactors, progress, &b.formFactorStats);
    const double ffSeconds = seconds() - t0;
    bar.finish();
    const uint32_t n = uint32_t(b.patches.size());
    std::printf("  %u patches (%.2f s), form factors %.2f s, %llu non-zeros, row sums %.4f..%.4f, reciprocity error %.4f\n",
                n, patchSeconds, ffSeconds, (unsigned long long)b.formFactors.nonZeros(), b.formFactorStats.rowSumMin,
                b.formFactorStats.rowSumMax, b.formFactorStats.reciprocityError);
    std::vector<glm::vec3> albedo;
    for (const bake::Patch& p : b.patches.patches) albedo.push_back(p.albedo);

    passes::FrameParams frame;
    frame.camera = passes::initialCamera(source);
    frame.lights = passes::initialLights(source);
    json base;
    base["scene"] = cornell ? "cornell-box" : sponza ? "sponza" : path.string();
    base["resolution"] = {extent.width, extent.height};
    base["frames"] = o.frames;

    std::vector<glm::vec3> b0;  // the scene's primary radiosity, from the first GPU run
    std::map<int, double> mbMs, iterMs;
    double denseBytes = 0, compressedBytes = 0, errMean = 0, errMax = 0, errEnergy = 0;
    for (int K : o.bounces) {
      if (g_interrupted) throw bake::Cancelled();
      bake::TransportStats ts;
      std::vector<bake::DenseRGB> T = bake::transportMatrices(b.formFactors, albedo, {K}, o.jobs, progress, &ts);
      bar.finish();
      for (bake::Compression c : {bake::Compression::Block16, bake::Compression::None}) {
        if (std::find(o.methods.begin(), o.methods.end(), "multibounce") == o.methods.end()) break;
        b.params.bounces = K;
        b.params.compression = c;
        double compressSeconds = 0;
        if (c != bake::Compression::None) {
          t0 = seconds();
          b.matrix = bake::compressMatrix(T[0], 16, o.jobs);
          compressSeconds = seconds() - t0;
          b.dense = {};
        } else {
          b.dense = T[0];
          b.matrix = {};
        }
        passes::Renderer r(ctx, render, {}, &b);
        if (b0.empty()) {
          r.renderOffscreen(frame, extent, false);
          b0 = r.radiosity()->readPrimary();
          measure(r, frame, extent, o.frames);  // warm-up (shader compilation, caches), not recorded
        }
        const Timing t = measure(r, frame, extent, o.frames);
        json rec = base;
        rec["method"] = "multibounce";
        rec["params"] = {{"patches", n}, {"target_patches", target}, {"rays_per_patch", o.rays},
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
          if (K == bake::kInfiniteBounces) {
            denseBytes = double(T[0].bytes()), compressedBytes = double(b.matrix.bytes());
            errMean = e.mean, errMax = e.max, errEnergy = e.energy;
          }
          mbMs[K] = t.giMs;
        } else {
          rec["matrix_bytes"] = T[0].bytes();
        }
        std::printf("  multibounce K=%s %-7s gi %.3f ms  frame %.3f ms\n", bake::bouncesName(K).c_str(),
                    bake::compressionName(c).c_str(), t.giMs, t.frameMs);
        out["records"].push_back(rec);
      }
      if (K > 0 && std::find(o.methods.begin(), o.methods.end(), "iterative") != o.methods.end()) {
        passes::RendererSettings settings;
        settings.gi.method = passes::GiMethod::Iterative;
        settings.gi.iterativeBounces = K;
        passes::Renderer r(ctx, render, settings, &b);
        const Timing t = measure(r, frame, extent, o.frames);
        json rec = base;
        rec["method"] = "iterative";
        rec["params"] = {{"patches", n}, {"target_patches", target}, {"rays_per_patch", o.rays}, {"bounces", K}};
        rec.update(timingJson(t));
        rec["gi_bytes"] = r.radiosity()->bytes();
        rec["bake_s"] = {{"patches", patchSeconds}, {"form factors", ffSeconds}};
        iterMs[K] = t.giMs;
        std::printf("  iterative   K=%d          gi %.3f ms  frame %.3f ms\n", K, t.giMs, t.frameMs);
        out["records"].push_back(rec);
      }
    }
    json s;
    s["scene"] = base["scene"];
    s["patches"] = n;
    if (mbMs.count(1) && mbMs.count(8)) s["multibounce_k8_over_k1"] = mbMs[8] / mbMs[1];
    if (mbMs.count(2) && mbMs.count(8)) s["multibounce_k8_over_k2"] = mbMs[8] / mbMs[2];
    if (mbMs.count(3) && iterMs.count(3)) s["iterative_k3_over_multibounce_k3"] = iterMs[3] / mbMs[3];
    if (compressedBytes > 0) {
      s["compression_ratio_inf"] = denseBytes / compressedBytes;
      s["compressed_rel_error_mean_inf"] = errMean;
      s["compressed_rel_error_max_inf"] = errMax;
      s["compressed_rel_error_energy_inf"] = errEnergy;
    }
    std::printf("  summary: %s\n", s.dump().c_str());
    out["summary"].push_back(s);
    std::ofstream f(o.jsonPath);  // rewritten after each patch count: an interrupted run keeps what it measured
    if (!f) throw Error(o.jsonPath + ": cannot write");
    f << out.dump(2) << "\n";
  }
  std::printf("wrote %s\n", o.jsonPath.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, [](int) { g_interrupted = true; });
  try {
    return run(parse(argc, argv));
  } catch (const bake::Cancelled&) {
    std::fprintf(stderr, "\nbench: interrupted (records measured so far are in the JSON file)\n");
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench: error: %s\n", e.what());
    return 1;
  }
}
