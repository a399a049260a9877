#include "apps/bench/options.h"

#include <algorithm>
#include <cstdio>

#include "apps/common/cli.h"
#include "engine//bake/transport.h"
#include "engine/error.h"

namespace bounce::bench {
namespace {

const std::vector<std::string> kMethods = {"multibounce", "iterative", "iterative-sparse", "temporal"};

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

std::string methodList() {
  std::string s;
  for (const std::string& m : kMethods) s += (s.empty() ? "" : ", ") + m;
  return s;
}

}  // namespace

const char* usage() {
  return R"(bench - the accuracy-vs-time sweep of bounce's GI methods

usage: bench [--scene cornell-box|sponza|PATH[,...]]
             [--methods multibounce,iterative,iterative-sparse,temporal]
             [--patches N,...] [--rays N,...] [--bounces K,...|inf] [--compression LIST]
             [--samples Q,...] [--blend w,...] [--vertex-gather R,...]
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
  --json           the benchmark records (../shared/design/bench-records.md)
  --csv            the same records as a table (default: the JSON path with .csv)
  --report         an HTML report in DIR: accuracy-vs-time plots per scene with the Pareto
                   front, the images side by side (ours, reference, error) and the table
)";
}

Options parseOptions(const std::vector<std::string>& args) {
  Options o;
  bool framesGiven = false;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw Error(a + ": missing value");
      return args[++i];
    };
    auto positive = [&](const std::string& v, uint32_t hi) { return cli::number<uint32_t>(a, v, 1, hi); };
    if (a == "--scene") {
      o.scenes = split(value());
      for (const std::string& s : o.scenes)
        if (s.empty()) throw Error("--scene: empty scene name");
    } else if (a == "--methods") {
      o.methods = split(value());
      for (const std::string& m : o.methods)
        if (std::find(kMethods.begin(), kMethods.end(), m) == kMethods.end())
          throw Error("--methods: unknown method '" + m + "' (this build has " + methodList() + ")");
    } else if (a == "--patches") {
      o.patches.clear();
      for (const std::string& p : split(value())) o.patches.push_back(positive(p, 100000));
    } else if (a == "--rays") {
      o.rays.clear();
      for (const std::string& p : split(value())) o.rays.push_back(positive(p, 1u << 20));
    } else if (a == "--bounces") {
      o.bounces.clear();
      for (const std::string& k : split(value()))
        o.bounces.push_back(k == "inf" ? bake::kInfiniteBounces : int(cli::number<uint32_t>(a, k, 1, 16)));
    } else if (a == "--compression") {
      o.compressions.clear();
      for (const std::string& c : split(value())) o.compressions.push_back(bake::parseCompression(c));
    } else if (a == "--drop-budget") {
      o.dropBudgets.clear();
      for (const std::string& d : split(value())) o.dropBudgets.push_back(cli::dropBudget(a, d));
    } else if (a == "--first-bounce") {
      o.firstBounces.clear();
      for (const std::string& f : split(value())) {
        try {
          o.firstBounces.push_back(bake::parseFirstBounce(f));
        } catch (const Error& e) {
          throw Error("--first-bounce: " + std::string(e.what()));
        }
      }
    } else if (a == "--patch-samples") {
      o.patchSamples = cli::number<uint32_t>(a, value(), 1, 64);
    } else if (a == "--sender-samples") {
      o.senderSamples.clear();
      for (const std::string& v : split(value())) {
        if (v != "on" && v != "off") throw Error("--sender-samples: '" + v + "' is not on or off");
        o.senderSamples.push_back(v == "on");
      }
    } else if (a == "--samples") {
      o.samples.clear();
      for (const std::string& q : split(value())) o.samples.push_back(cli::number<uint32_t>(a, q, 1, 256));
    } else if (a == "--vertex-gather") {
      o.vertexGather.clear();
      for (const std::string& r : split(value())) o.vertexGather.push_back(cli::vertexGatherRays(a, r));
    } else if (a == "--blend") {
      o.blends.clear();
      for (const std::string& w : split(value())) o.blends.push_back(cli::number<float>(a, w, 0.0f, 0.999f));
    } else if (a == "--frames") {
      framesGiven = true;
      o.frames = positive(value(), 10000);
    } else if (a == "--jobs") o.jobs = positive(value(), 1024);
    else if (a == "--size") {
      const std::string v = value();
      const size_t x = v.find('x');
      if (x == std::string::npos) throw Error("--size " + v + ": expected WxH");
      o.width = cli::number<uint32_t>("--size", v.substr(0, x), 16, 16384);
      o.height = cli::number<uint32_t>("--size", v.substr(x + 1), 16, 16384);
    } else if (a == "--quick") o.quick = true;
    else if (a == "--reference-spp") o.referenceSpp = positive(value(), 1u << 16);
    else if (a == "--reference-cache") o.referenceCache = value();
    else if (a == "--no-reference") o.accuracy = false;
    else if (a == "--json") o.jsonPath = value();
    else if (a == "--csv") o.csvPath = value();
    else if (a == "--report") o.reportDir = value();
    else if (a == "--help" || a == "-h") throw Error("--help must come alone");
    else throw Error("unknown option " + a + " (see --help)");
  }
  if (o.jsonPath.empty()) throw Error("--json FILE is required");
  if (o.csvPath.empty()) o.csvPath = std::filesystem::path(o.jsonPath).replace_extension(".csv").string();
  if (o.compressions.empty()) throw Error("--compression: no compression given");
  if (o.bounces.empty())
    o.bounces = o.quick ? std::vector<int>{1, 3, 8, bake::kInfiniteBounces}
                        : std::vector<int>{1, 2, 3, 5, 8, bake::kInfiniteBounces};
  if (o.rays.empty()) o.rays = o.quick ? std::vector<uint32_t>{1024} : std::vector<uint32_t>{256, 1024};
  if (o.quick && !framesGiven) o.frames = 5;
  if (o.samples.empty()) o.samples = o.quick ? std::vector<uint32_t>{8, 32} : std::vector<uint32_t>{8, 16, 32, 64, 128};
  if (o.blends.empty()) throw Error("--blend: no value given");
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
