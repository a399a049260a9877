#include "apps/bench/scene_run.h"

#include <cctype>
#include <cstdio>

#include "apps/bench/measure.h"
#include "apps/bench/reference_cache.h"
#include "apps/bench/report.h"
#include "engine/camera/scene_view.h"
#include "engine/error.h"
#include "engine/image/image_io.h"
#include "engine/metrics/metrics.h"

namespace bounce::bench {
namespace {

std::filesystem::path scenePath(const std::string& name) {
  if (name == "cornell-box") return scene::builtinCornellBoxPath();
  if (name == "sponza") {
    const std::filesystem::path p = std::filesystem::path(BOUNCE_SOURCE_DIR) / "../shared/content/sponza/Sponza.gltf";
    if (!std::filesystem::exists(p)) throw Error(p.string() + ": Sponza not found (../shared is absent)");
    return p;
  }
  return name;
}

void savePng(const std::filesystem::path& p, const image::ImageRGBA8& img) {
  std::filesystem::create_directories(p.parent_path());
  image::writePng(p, img);
}

}  // namespace

// A file-name-safe form of a label.
std::string slug(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '-';
  return s;
}

void openScene(SceneRun& s, const std::string& name) {
  const Options& o = s.o;
  const std::filesystem::path path = scenePath(name);
  const bool cornell = name == "cornell-box", sponza = name == "sponza";
  s.label = cornell ? "cornell-box" : sponza ? "sponza" : path.string();
  s.source = scene::loadScene(path);
  s.extent = {o.width ? o.width : (cornell ? 512u : 1280u), o.height ? o.height : (cornell ? 512u : 720u)};
  s.frame.camera = camera::initialCamera(s.source);
  s.frame.lights = camera::initialLights(s.source);
  s.accuracy = o.accuracy;
  if (!o.reportDir.empty()) s.imageDir = std::filesystem::path(o.reportDir) / slug(s.label);
  s.sceneHash = scene::hashScene(s.source);
}

void loadReference(SceneRun& s, const std::string& name) {
  ReferenceRequest req{&s.source, s.sceneHash, s.frame.camera, s.frame.lights};
  req.settings.width = s.extent.width;
  req.settings.height = s.extent.height;
  req.settings.spp = referenceSpp(s.o, name);
  req.settings.jobs = s.o.jobs;
  std::string log;
  cli::ProgressBar& bar = s.bar;
  const pathtrace::ProgressFn ptProgress = [&bar](const pathtrace::PathTraceProgress& p) {
    bar.report("reference", double(p.samplesDone) / p.samplesTotal);
  };
  const ReferenceImages ref = loadOrRenderReference(s.o.referenceCache, req, ptProgress, &g_interrupted, &log);
  bar.finish();
  std::printf("%s: reference %s\n", s.label.c_str(), log.c_str());
  s.reference = {ref.full, ref.direct, ref.indirect};
  nlohmann::json rj = {{"spp", ref.spp},   {"width", s.extent.width},       {"height", s.extent.height},
                       {"cached", ref.cached}, {"rendered_spp", ref.renderedSpp}, {"render_s", ref.seconds},
                       {"cache", ref.dir.string()}};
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
  s.out["references"][s.label] = rj;
}

void addAccuracy(SceneRun& s, passes::Renderer& r, const FrameSet& direct, nlohmann::json& rec) {
  if (!s.accuracy) return;
  FrameSet ours;
  ours.full = r.renderOffscreen(s.frame, s.extent, true).hdr;
  ours.direct = direct.direct;
  ours.indirect = indirectOf(ours.full, ours.direct);
  rec.update(accuracyFields(ours, s.reference, s.display));
  if (!s.imageDir.empty()) rec["images"] = saveImages(s, slug(recordLabel(rec)), ours, s.reference);
}

nlohmann::json saveImages(SceneRun& s, const std::string& id, const FrameSet& ours, const FrameSet& reference) {
  const std::string dir = s.imageDir.filename().string();
  savePng(s.imageDir / (id + ".png"), displayImage(ours.full, s.display));
  savePng(s.imageDir / (id + "_indirect.png"), displayImage(ours.indirect, s.display));
  savePng(s.imageDir / (id + "_error.png"), metrics::relativeErrorImage(ours.full, reference.full, 0.5));
  savePng(s.imageDir / (id + "_error_indirect.png"), metrics::relativeErrorImage(ours.indirect, reference.indirect, 0.5));
  return {{"full", dir + "/" + id + ".png"},
          {"indirect", dir + "/" + id + "_indirect.png"},
          {"error", dir + "/" + id + "_error.png"},
          {"error_indirect", dir + "/" + id + "_error_indirect.png"}};
}

}  // namespace bounce::bench
