#include "apps/bench/options.h"

#include <algorithm>
#include <cstdio>

#include "apps/common/args.h"
#include "apps/common/bake_flags.h"
#include "apps/common/cli.h"
#include "engine/bake/transport.h"
#include "engine/error.h"

namespace bounce::bench {
namespace {

const std::vector<std::string> kMethods = {"multibounce", "iterative", "iterative-sparse", "temporal", "local"};

std::string methodList() {
  std::string s;
  for (const std::string& m : kMethods) s += (s.empty() ? "" : ", ") + m;
  return s;
}

std::string sceneName(const std::string& flag, const std::string& name) {
  if (name.empty()) throw Error(flag + ": empty scene name");
  return name;
}

std::string methodName(const std::string& flag, const std::string& name) {
  if (std::find(kMethods.begin(), kMethods.end(), name) == kMethods.end())
    throw Error(flag + ": unknown method '" + name + "' (this build has " + methodList() + ")");
  return name;
}

uint32_t temporalSamples(const std::string& flag, const std::string& text) {
  return cli::number<uint32_t>(flag, text, 1, 256);
}

float blend(const std::string& flag, const std::string& text) { return cli::number<float>(flag, text, 0.0f, 0.999f); }

uint32_t localBudget(const std::string& flag, const std::string& text) {
  return cli::number<uint32_t>(flag, text, 64, 16384);
}

uint32_t opsBudget(const std::string& flag, const std::string& text) { return cli::number<uint32_t>(flag, text, 1, 4096); }

// The defaults that depend on --quick.
void completeDefaults(Options& o, bool framesGiven, bool localFramesGiven) {
  if (o.csvPath.empty()) o.csvPath = std::filesystem::path(o.jsonPath).replace_extension(".csv").string();
  if (o.bounces.empty())
    o.bounces = o.quick ? std::vector<int>{1, 3, 8, bake::kInfiniteBounces}
                        : std::vector<int>{1, 2, 3, 5, 8, bake::kInfiniteBounces};
  if (o.rays.empty()) o.rays = o.quick ? std::vector<uint32_t>{1024} : std::vector<uint32_t>{256, 1024};
  if (o.quick && !framesGiven) o.frames = 5;
  if (o.quick && !localFramesGiven) o.localFrames = 8;
  if (o.samples.empty()) o.samples = o.quick ? std::vector<uint32_t>{8, 32} : std::vector<uint32_t>{8, 16, 32, 64, 128};
}

}  // namespace

std::string usage() {
  return R"(bench - the accuracy-vs-time sweep of bounce's GI methods

usage: bench [--scene cornell-box|sponza|PATH[,...]]
             [--methods multibounce,iterative,iterative-sparse,temporal,local]
             [--patches N,...] [--rays N,...] [--bounces K,...|inf] [--compression LIST]
             [--samples Q,...] [--blend w,...] [--vertex-gather R,...]
             [--local-patches N,...] [--ops-budget K,...] [--local-frames N]
             [--local-global-patches N] [--camera-path FILE] [--store-cache DIR]
             [--frames N] [--size WxH] [--jobs N] [--quick]
             [--reference-spp N] [--reference-cache DIR] [--no-reference]
             --json FILE [--csv FILE] [--report DIR]

For every scene and every combination of method and knobs it measures the GPU time per frame
of the GI passes and of the whole frame, GPU memory of the GI resources, bake time per stage,
the compressed matrix's error, and the accuracy (SSIM, PSNR, relative MSE) of the full and the
indirect-only image against a path-traced reference, cached on disk by scene, camera, lights
and settings.

  --scene          scenes, comma-separated: the built-in Cornell Box (default), Crytek Sponza
                   from ../shared, or glTF files
  --patches        target patch counts (default: Cornell 256,512,1024,4096; Sponza 4096,8192; others 2048)
  --rays           rays per patch of the form factors (default 256,1024)
  --bounces        multi-bounce K values, inf = infinitely many (default 1,2,3,5,8,inf);
                   the iterative gather runs the finite ones
  --compression    block16, block8, none (default block16,none)
  --drop-budget    drop budgets of block16 and block8, 0..0.05 (default 0: every block is
                   kept); the first one is the one the summaries and the temporal method use
  --first-bounce   where block16 and block8 keep the first bounce: auto (default), separate
                   (gathered exactly from F's non-zeros beside the blocks of T - F) or
                   in-matrix; the first one feeds the summaries, like --drop-budget's
  --patch-samples  light-injection samples per patch, 1..64 (default 8), which are also the
                   first bounce's sender samples
  --sender-samples where the first bounce is outside the matrix, gather it over the senders'
                   injection samples (on, default) or their patches' mean (off); on,off
                   measures both; the first one feeds the summaries
  --samples        temporal: alias-table samples Q per patch per frame (default 8,16,32,64,128)
  --blend          temporal: history weight w (default 0.9)
  --vertex-gather  rays per render vertex of the vertex gather, 0 = none (default 0): each
                   value above 0 adds a multi-bounce record (block16, the largest K) whose
                   vertices gather the patches' radiosity instead of blending their H
                   The temporal method samples the block16 matrix of the largest K (inf if
                   given); it also records the lag after a light jump, the flicker under
                   static light and the error along a smoothly moving light.
  --local-patches  local: the local set's budgets N_L, 64..16384 (default 4096; at most the
                   scene's patches). The local method bakes a scene-wide store per patch target
                   and ray count (kept in --store-cache) and walks the scene's camera path
                   (sponza-walk, corridor-walk, cornell-orbit; or --camera-path) with the
                   local-matrix GI, SSIM measured at 3 frames of it
  --ops-budget     local: patches changed per update of the local operator (default 64)
  --local-frames   local: frames of the walk (default 24; quick 8)
  --local-global-patches  local: also the global matrix of this many patches at the same
                   sampled frames (default: none)
  --camera-path    local: the walk instead of the scene's own
  --store-cache    local: where stores are kept (default out/store-cache)
  --frames         timed frames per configuration (default 9; the median is recorded)
  --size           image size (default: Cornell 512x512, other scenes 1280x720)
  --quick          one patch count (the first; Cornell 1024), 1024 rays, bounces 1,3,8,inf,
                   Q 8,32, 5 frames, a 512-spp (Cornell) or 64-spp reference: a few minutes on 2 cores
  --reference-spp  samples per pixel of the reference (default 1024; Sponza at 256 spp agrees
                   with another 256-spp render only to SSIM 0.85). A cached render with fewer
                   samples is continued, one with more is used as it is
  --reference-cache  where references are kept (default out/reference-cache); an interrupted
                   reference keeps its completed samples there
  --no-reference   timings only (no accuracy fields)
  --json           the benchmark records (docs/bench-records.md)
  --csv            the same records as a table (default: the JSON path with .csv)
  --report         an HTML report in DIR: accuracy-vs-time plots per scene with the Pareto
                   front, the images side by side (ours, reference, error) and the table

Ctrl-C stops the sweep and keeps what was measured (the files are rewritten after each
patch count; exit code 130). Bad options exit with code 2, a scene or bake that fails with 1.
)";
}

Options parseOptions(const std::vector<std::string>& args) {
  Options o;
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    o.help = true;
    return o;
  }
  bool framesGiven = false, localFramesGiven = false;
  cli::parseFlags(args, [&](cli::Args& a) {
    if (cli::parseBakeFlagList(a, o)) return true;
    if (a.is("--scene")) o.scenes = a.list(sceneName);
    else if (a.is("--methods")) o.methods = a.list(methodName);
    else if (a.is("--samples")) o.samples = a.list(temporalSamples);
    else if (a.is("--blend")) o.blends = a.list(blend);
    else if (a.is("--local-patches")) o.localPatches = a.list(localBudget);
    else if (a.is("--ops-budget")) o.opsBudgets = a.list(opsBudget);
    else if (a.is("--local-frames")) {
      localFramesGiven = true;
      o.localFrames = a.number<uint32_t>(1, 100000);
    } else if (a.is("--local-global-patches")) o.localGlobalPatches = a.number<uint32_t>(1, 100000);
    else if (a.is("--camera-path")) o.cameraPath = a.value();
    else if (a.is("--store-cache")) o.storeCache = a.value();
    else if (a.is("--frames")) {
      framesGiven = true;
      o.frames = a.number<uint32_t>(1, 10000);
    } else if (a.is("--size")) {
      const cli::Size size = cli::imageSize(a.flag(), a.value(), 16);
      o.width = size.width;
      o.height = size.height;
    } else if (a.is("--quick")) o.quick = true;
    else if (a.is("--reference-spp")) o.referenceSpp = a.number<uint32_t>(1, 1u << 16);
    else if (a.is("--reference-cache")) o.referenceCache = a.value();
    else if (a.is("--no-reference")) o.accuracy = false;
    else if (a.is("--json")) o.jsonPath = a.value();
    else if (a.is("--csv")) o.csvPath = a.value();
    else if (a.is("--report")) o.reportDir = a.value();
    else if (a.isHelp()) throw Error("--help must come alone");
    else return false;
    return true;
  });
  if (o.jsonPath.empty()) throw Error("--json FILE is required");
  completeDefaults(o, framesGiven, localFramesGiven);
  return o;
}

bool wants(const Options& o, const std::string& method) {
  return std::find(o.methods.begin(), o.methods.end(), method) != o.methods.end();
}

std::vector<uint32_t> patchTargets(const Options& o, const std::string& scene) {
  std::vector<uint32_t> counts = o.patches;
  if (counts.empty())
    counts = scene == "cornell-box" ? std::vector<uint32_t>{256, 512, 1024, 4096}
             : scene == "sponza"    ? std::vector<uint32_t>{4096, 8192}
                                    : std::vector<uint32_t>{2048};
  if (o.quick) counts = {o.patches.empty() && scene == "cornell-box" ? 1024u : counts.front()};
  return counts;
}

uint32_t referenceSpp(const Options& o, const std::string& scene) {
  if (o.referenceSpp) return o.referenceSpp;
  const bool cornell = scene == "cornell-box";
  return o.quick ? (cornell ? 512 : 64) : 1024;
}

}  // namespace bounce::bench
