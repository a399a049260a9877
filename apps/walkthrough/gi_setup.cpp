#include "apps/walkthrough/gi_setup.h"

#include <cstdio>
#include <string>

#include "apps/common/clock.h"
#include "apps/common/progress_bar.h"
#include "engine/bake/bake_scene.h"
#include "engine/error.h"
#include "engine/local/store_bake.h"
#include "passes/local_matrix/local_radiosity.h"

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

// --gi auto lights scenes above this many target patches with the local matrix: the global
// one would need 12 N^2 bytes (3.2 GB here) and an N^3 LU to bake.
constexpr uint32_t kLocalAbovePatches = 16384;

}  // namespace

std::unique_ptr<passes::Renderer> makeRenderer(const vk::Context& ctx, const scene::Scene& scene, const GiSetup& gi,
                                               const passes::RendererSettings& settings, const Options& o) {
  if (gi.store) {
    const local::PatchStore& store = *gi.store;
    passes::LocalGiOptions options;
    options.streamer.set.budget = std::min(o.localPatches, store.patchCount());
    options.streamer.set.maxSwaps = o.localSwaps;
    auto rows = [&store](uint32_t p) {
      const local::StoreRow r = store.formFactorRow(p);
      return local::RowView{r.columns, r.values};
    };
    auto chain = std::make_unique<passes::LocalRadiosity>(ctx, store.patchSet(),
                                                          uint32_t(gi.renderScene.vertices.size()), rows, options);
    return std::make_unique<passes::Renderer>(ctx, gi.renderScene, settings, std::move(chain));
  }
  return std::make_unique<passes::Renderer>(ctx, gi.baked ? gi.renderScene : scene, settings,
                                            gi.baked ? &*gi.baked : nullptr);
}

GiSetup setUpGi(const Options& o, const scene::Scene& scene, const std::filesystem::path& scenePath,
                const std::atomic<bool>* cancel) {
  GiSetup gi;
  gi.options = giOptions(o);
  if (o.gi == "off") return gi;
  const bake::BakeParams& bp = o.bakeParams;
  const bool local = o.gi == "local" || (o.gi == "auto" && bp.patches.patchSize == 0 &&
                                         bp.patches.targetCount > kLocalAbovePatches);
  if (local) {
    const std::filesystem::path file = o.storeFile.empty()
                                           ? std::filesystem::path("bake") / (scenePath.stem().string() + ".bounce-store")
                                           : o.storeFile;
    const double start = cli::nowMs();
    cli::ProgressBar bar(stderr);
    bake::Progress progress;
    progress.cancel = cancel;
    progress.report = [&bar](const std::string& stage, double f) { bar.report(stage, f); };
    local::StoreParams params;
    params.patches = bp.patches;
    params.formFactors = bp.formFactors;
    local::StoreBakeOptions bo;
    bo.jobs = bp.formFactors.jobs;
    std::string log;
    gi.store = local::openOrBakeStore(file, scene, params, bo, progress, &log, o.rebake);
    bar.finish();
    std::printf("%s", log.c_str());
    gi.renderScene = gi.store->renderSceneFor(scene);
    std::printf("gi: local matrix, %u of %u patches near the camera, %u changed an update, %.0f ms to load or bake\n",
                std::min(o.localPatches, gi.store->patchCount()), gi.store->patchCount(), o.localSwaps,
                cli::nowMs() - start);
    return gi;
  }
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
