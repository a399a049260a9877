#include "apps/walkthrough/gi_setup.h"

#include <cstdio>
#include <string>

#include "apps/common/clock.h"
#include "apps/common/progress_bar.h"
#include "engine/bake/bake_scene.h"

namespace bounce::walkthrough {
namespace {

// --gi as renderer options; auto starts as multibounce and is chosen when the bake is there.
passes::RadiosityOptions giOptions(const Options& o) {
  passes::RadiosityOptions gi;
  const bool iterative = o.gi == "iterative" || o.gi == "iterative-sparse";
  gi.method = iterative ? passes::GiMethod::Iterative
              : o.gi == "temporal" ? passes::GiMethod::Temporal
                                   : passes::GiMethod::MultiBounce;
  gi.iterativeBounces = o.iterativeBounces;
  gi.iterativeSparse = o.gi == "iterative-sparse";
  gi.temporal.samples = o.samples;
  gi.temporal.blend = o.blend;
  return gi;
}

// --gi auto: of the matrix gather and the classic gather over F's non-zeros, the one that
// reads fewer bytes per frame (passes::chooseGi).
void chooseAuto(const bake::Bake& baked, int bounces, passes::RadiosityOptions& gi) {
  const passes::GiChoice c = passes::chooseGi(baked);
  gi.method = c.method;
  gi.iterativeSparse = c.iterativeSparse;
  if (c.iterativeSparse) gi.iterativeBounces = c.iterativeBounces;
  if (c.sparseBytes)
    std::printf("gi auto: %s (per frame: the matrix %.2f MB, F's non-zeros %.2f MB over %d bounces)\n",
                c.iterativeSparse ? "iterative-sparse" : "multibounce", double(c.gatherBytes) / 1e6,
                double(c.sparseBytes) / 1e6, bounces);
}

// "iterative-sparse, 3 bounces per frame", "multi-bounce matrix, inf bounces, block16", ...
std::string methodDescription(const Options& o, const passes::RadiosityOptions& gi, const bake::BakeParams& bp) {
  const std::string matrix = bake::bouncesName(bp.bounces) + " bounces, " + bake::compressionName(bp.compression);
  if (gi.method == passes::GiMethod::Iterative)
    return std::string(gi.iterativeSparse ? "iterative-sparse" : "iterative") + ", " +
           std::to_string(gi.iterativeBounces) + " bounces per frame";
  if (gi.method == passes::GiMethod::Temporal)
    return "temporal, " + std::to_string(o.samples) + " samples per patch, blend " +
           std::to_string(o.blend).substr(0, 5) + ", " + matrix;
  return "multi-bounce matrix, " + matrix;
}

}  // namespace

GiSetup setUpGi(const Options& o, const scene::Scene& scene, const std::filesystem::path& scenePath,
                const std::atomic<bool>* cancel) {
  GiSetup gi;
  gi.options = giOptions(o);
  if (o.gi == "off") return gi;
  const bake::BakeParams& bp = o.bakeParams;
  const std::filesystem::path file =
      o.bakeFile.empty() ? std::filesystem::path("bake") / (scenePath.stem().string() + ".bounce-bake") : o.bakeFile;
  const double bakeStart = cli::nowMs();
  cli::ProgressBar bar(stderr);
  bake::Progress progress;
  progress.cancel = cancel;
  progress.report = [&bar](const std::string& stage, double f) { bar.report(stage, f); };
  gi.baked = bake::loadOrBake(file, scene, bp, &gi.renderScene, progress, nullptr, o.rebake);
  bar.finish();
  if (o.gi == "auto") chooseAuto(*gi.baked, bp.bounces, gi.options);
  std::printf("gi: %zu patches, %s, %.0f ms to load or bake\n", gi.baked->patches.size(),
              methodDescription(o, gi.options, bp).c_str(), cli::nowMs() - bakeStart);
  return gi;
}

void describeTemporal(const passes::Renderer& renderer, const GiSetup& gi) {
  const passes::RadiosityPasses* passes = renderer.radiosity();
  if (!passes || !passes->temporal()) return;
  std::printf("gi: alias tables %.2f MB, compressed matrix %.2f MB; settles in %u frames\n",
              double(passes->temporal()->tableBytes()) / 1e6,
              double(bake::storedBytes(gi.baked->matrix, gi.baked->formFactors)) / 1e6, passes->settleFrames());
}

}  // namespace bounce::walkthrough
