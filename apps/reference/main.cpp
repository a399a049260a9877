// reference: path-traced ground truth of the scene the engine renders (engine/pathtrace), with
// the engine's initial camera and lights (or a camera path's frame), written as HDR images
// (full, direct-only, indirect-only) and as PNGs through the engine's display transform.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "apps/common/app_main.h"
#include "apps/common/clock.h"
#include "apps/reference/options.h"
#include "engine/camera/scene_view.h"
#include "engine/camera/camera_path_file.h"
#include "engine/colour/display_transform.h"
#include "engine/error.h"
#include "engine/image/image_io.h"
#include "engine/pathtrace/path_tracer.h"
#include "engine/scene/scene.h"

using namespace bounce;

namespace {

std::atomic<bool> g_interrupted{false};
void onSignal(int) { g_interrupted = true; }

// CPU time of the whole process (all threads): on a shared machine the wall clock also counts
// other programs' turns, so speeds are given per CPU second as well.
double cpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

std::string duration(double seconds) {
  char buf[32];
  if (!std::isfinite(seconds)) return "?";
  if (seconds < 100) std::snprintf(buf, sizeof buf, "%.1f s", seconds);
  else if (seconds < 6000) std::snprintf(buf, sizeof buf, "%d min %02d s", int(seconds) / 60, int(seconds) % 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", seconds / 3600);
  return buf;
}

void progressBar(const pathtrace::PathTraceProgress& p) {
  constexpr int kWidth = 30;
  const double f = double(p.samplesDone) / double(p.samplesTotal);
  const int filled = int(f * kWidth);
  char bar[kWidth + 1];
  for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
  bar[kWidth] = 0;
  const double rate = p.seconds > 0 ? double(p.paths) / p.seconds : 0;
  const double eta = p.samplesDone ? p.seconds * (double(p.samplesTotal) / p.samplesDone - 1) : NAN;
  std::fprintf(stderr, "\r[%s] %u/%u spp  %.2f M samples/s  %.1f M rays/s  ETA %s   ", bar, p.samplesDone,
               p.samplesTotal, rate * 1e-6, p.seconds > 0 ? double(p.rays) / p.seconds * 1e-6 : 0.0,
               duration(eta).c_str());
}

void writeImages(const std::filesystem::path& dir, const std::string& stem, const image::ImageRGBA32F& hdr,
                 const colour::DisplayTransform& display, float exposure) {
  image::writeExr(dir / (stem + ".exr"), hdr);
  image::ImageRGBA32F encoded = hdr;
  display.applyCpu(encoded.pixels.data(), encoded.pixelCount(), exposure);
  image::writePng(dir / (stem + ".png"), image::quantizeToRgba8(encoded));
}

// reference.json: the settings, the camera, and the render's speed.
nlohmann::json runRecord(const reference::Options& o, const std::filesystem::path& scenePath,
                         const pathtrace::PathTraceSettings& settings, const camera::CameraPose& pose,
                         std::optional<uint64_t> pathFrame, double buildMs, const pathtrace::PathTraceResult& r,
                         double cpu) {
  nlohmann::json j;
  j["scene"] = scenePath.string();
  j["width"] = settings.width;
  j["height"] = settings.height;
  j["spp"] = r.samples;
  j["sppRequested"] = settings.spp;
  j["interrupted"] = r.cancelled;
  j["maxBounces"] = settings.maxBounces;
  j["rrStart"] = settings.rrStart;
  j["seed"] = settings.seed;
  j["first_sample"] = settings.firstSample;
  j["jitter"] = settings.jitter;
  j["camera"] = {{"position", {pose.position.x, pose.position.y, pose.position.z}},
                 {"orientation", {pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z}},
                 {"yfov", pose.yfov}};
  if (pathFrame) j["cameraPath"] = {{"file", o.cameraPath.string()}, {"frame", *pathFrame}, {"frames", o.frames}};
  j["view"] = o.view;
  j["exposure"] = o.exposure;
  j["bvhMs"] = buildMs;
  j["renderSeconds"] = r.seconds;
  j["renderCpuSeconds"] = cpu;
  j["samplesPerCpuSecond"] = cpu > 0 ? double(r.paths) / cpu : 0.0;
  j["samplesPerSecond"] = r.samplesPerSecond();
  j["raysPerSecond"] = r.seconds > 0 ? double(r.rays) / r.seconds : 0.0;
  j["droppedSamples"] = r.droppedSamples;
  return j;
}

pathtrace::PathTraceSettings traceSettings(const reference::Options& o, const scene::Scene& scene) {
  pathtrace::PathTraceSettings settings;
  settings.width = o.width.value_or(1280);
  settings.height = o.height.value_or(720);
  // walkthrough's rule for the default size (square for a square glTF camera), at 512.
  if (!o.width && !scene.cameras.empty() && std::abs(scene.cameras.front().aspect - 1.0f) < 1e-3f)
    settings.width = settings.height = 512;
  settings.spp = o.spp;
  settings.maxBounces = o.bounces;
  settings.seed = o.seed;
  settings.firstSample = o.firstSample;
  settings.jobs = o.jobs;
  settings.jitter = o.jitter;
  return settings;
}

int run(const reference::Options& o) {
  const std::filesystem::path scenePath = o.scene.empty() ? scene::builtinCornellBoxPath() : o.scene;
  const double loadStart = cli::nowMs();
  const scene::Scene scene = scene::loadScene(scenePath);
  std::printf("scene %s: %zu triangles, %zu materials, %zu lights (%.0f ms)\n", scenePath.string().c_str(),
              scene.triangleCount(), scene.materials.size(), scene.lights.size(), cli::nowMs() - loadStart);
  const colour::DisplayTransform display(o.view);  // before the render: a bad view fails fast

  std::unique_ptr<camera::CameraPath> path;
  if (!o.cameraPath.empty()) path = std::make_unique<camera::CameraPath>(camera::loadCameraPath(o.cameraPath));

  const pathtrace::PathTraceSettings settings = traceSettings(o, scene);

  camera::CameraPose pose = camera::initialCamera(scene);
  std::vector<scene::Light> lights = camera::initialLights(scene);
  uint64_t frame = 0;
  if (path) {
    frame = o.frame.value_or(o.frames - 1);
    pose = path->evaluateAtFrame(frame, o.frames);
    lights = camera::lightsAt(lights, path.get(), path->timeAtFrame(frame, o.frames));
  }

  const double buildStart = cli::nowMs();
  const pathtrace::PathTracer tracer(scene);
  const double buildMs = cli::nowMs() - buildStart;
  std::printf("BVH built in %.0f ms; rendering %ux%u, %u spp, %u bounces, seed %llu\n", buildMs, settings.width,
              settings.height, settings.spp, settings.maxBounces, (unsigned long long)settings.seed);
  std::fflush(stdout);

  std::signal(SIGINT, onSignal);
  pathtrace::ProgressFn progress;
  if (!o.quiet) progress = progressBar;
  const double cpuStart = cpuSeconds();
  const pathtrace::PathTraceResult r = tracer.render(pose, lights, settings, progress, &g_interrupted);
  const double cpu = cpuSeconds() - cpuStart;
  if (!o.quiet) std::fprintf(stderr, "\n");
  std::signal(SIGINT, SIG_DFL);

  if (r.samples == 0) {
    std::fprintf(stderr, "reference: interrupted before the first pass completed; nothing written\n");
    return cli::kExitInterrupted;
  }
  std::filesystem::create_directories(o.outDir);
  writeImages(o.outDir, "reference", r.full, display, o.exposure);
  writeImages(o.outDir, "reference_direct", r.direct, display, o.exposure);
  writeImages(o.outDir, "reference_indirect", r.indirect, display, o.exposure);

  const nlohmann::json j = runRecord(o, scenePath, settings, pose, path ? std::optional(frame) : std::nullopt, buildMs, r, cpu);
  {
    std::ofstream out(o.outDir / "reference.json");
    if (!out) throw Error((o.outDir / "reference.json").string() + ": cannot write");
    out << j.dump(2) << "\n";
  }
  std::printf("%u spp in %.2f s: %.2f M samples/s, %.2f M rays/s (%.2f CPU s: %.2f M samples, %.2f M rays per CPU s)\n",
              r.samples, r.seconds, r.samplesPerSecond() * 1e-6, r.seconds > 0 ? double(r.rays) / r.seconds * 1e-6 : 0.0,
              cpu, cpu > 0 ? double(r.paths) / cpu * 1e-6 : 0.0, cpu > 0 ? double(r.rays) / cpu * 1e-6 : 0.0);
  if (r.droppedSamples) std::fprintf(stderr, "warning: %llu non-finite samples dropped\n", (unsigned long long)r.droppedSamples);
  std::printf("wrote %s/reference{,_direct,_indirect}.{exr,png} and reference.json\n", o.outDir.string().c_str());
  if (r.cancelled) {
    std::fprintf(stderr, "reference: interrupted: the images hold %u of %u spp\n", r.samples, settings.spp);
    return cli::kExitInterrupted;
  }
  return cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return cli::appMain({"reference", reference::usage()}, argc, argv, reference::parseOptions, run);
}
