#include "apps/bake/options.h"

#include <charconv>
#include <cmath>

#include "apps/common/cli.h"
#include "engine/error.h"

namespace bounce::bakeapp {
using cli::number;

const char* usage() {
  return R"(bake - precompute bounce's radiosity for a scene: patches, form factors, the
multi-bounce transport matrix and its compression, written to one bake file

usage: bake [options]
  --scene PATH|cornell-box  glTF 2.0 scene (default: the built-in Cornell Box)
  --patches N          target patch count, 1..1000000 (default 1024)
  --patch-size S       patch size in scene units instead of a count
  --rays R             form-factor rays per patch, 16..1048576 (default 1024)
  --samples S          light-injection points per patch, 1..64 (default 8)
  --vertex-gather R    rays per render vertex of the vertex gather, 16..1023, or 0 (default:
                       none; the vertices blend the patches' irradiance)
  --bounces K|inf      bounces in the matrix, 1..16 or inf (default inf)
  --compression C      block16 (default), block8 or none (dense fp32)
  --drop-budget F      largest share of a patch's light that dropped near-empty blocks may
                       carry, 0..0.05 (default 0: every block is kept; see README)
  --first-bounce M     auto (default), separate or in-matrix: whether the compressed matrix
                       leaves the first bounce to an exact gather over F's non-zeros (auto:
                       where they weigh at most a quarter of the blocks; see README)
  --sender-samples S   on (default) or off: where the first bounce is outside the matrix,
                       gather it over the senders' injection samples or their patches' mean
  --seed N             random seed of the form-factor rays (default 1)
  --jobs N             threads, 1..1024 (default: all cores)
  --out FILE           bake file (default: bake/<scene file name>.bounce-bake)
  --force              bake even if FILE is a valid bake for this scene and parameters
  --help               this text

The walkthrough's defaults ask for the same bake, so it loads this file. Ctrl-C stops the
bake without writing anything (exit code 130); bad input exits with code 2.
)";
}

bake::BakeParams Options::params() const {
  bake::BakeParams p;
  if (patchSize) p.patches.patchSize = *patchSize;
  if (patches) p.patches.targetCount = *patches;
  p.patches.samplesPerPatch = samples;
  p.formFactors.raysPerPatch = rays;
  p.formFactors.seed = seed;
  p.formFactors.jobs = jobs;
  p.vertexGather.rays = vertexGather;
  p.vertexGather.seed = seed;
  p.bounces = bounces;
  p.compression = compression;
  p.dropBudget = dropBudget;
  p.firstBounce = firstBounce;
  p.senderSamples = senderSamples;
  return p;
}

Options parseOptions(const std::vector<std::string>& args) {
  Options o;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw Error(a + ": missing value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") o.help = true;
    else if (a == "--scene") {
      o.scene = value();
      if (o.scene.empty()) throw Error("--scene: empty path");
    } else if (a == "--patches") o.patches = number<uint32_t>(a, value(), 1, 1000000);
    else if (a == "--patch-size") {
      const std::string& v = value();
      float s = 0;
      auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), s);
      if (ec != std::errc() || ptr != v.data() + v.size() || !std::isfinite(s) || !(s > 0))
        throw Error("--patch-size " + v + ": expected a size > 0 in scene units");
      o.patchSize = s;
    } else if (a == "--rays") o.rays = number<uint32_t>(a, value(), 16, 1u << 20);
    else if (a == "--vertex-gather") o.vertexGather = cli::vertexGatherRays(a, value());
    else if (a == "--samples") o.samples = number<uint32_t>(a, value(), 1, 64);
    else if (a == "--bounces") {
      const std::string& v = value();
      o.bounces = v == "inf" ? bake::kInfiniteBounces : number<int>(a, v, 1, bake::kMaxBounces);
    } else if (a == "--compression") {
      const std::string& v = value();
      if (v == "none") o.compression = bake::Compression::None;
      else if (v == "block8") o.compression = bake::Compression::Block8;
      else if (v == "block16") o.compression = bake::Compression::Block16;
      else throw Error("--compression " + v + ": use block16, block8 or none");
    } else if (a == "--drop-budget") o.dropBudget = cli::dropBudget(a, value());
    else if (a == "--first-bounce") o.firstBounce = cli::firstBounce(a, value());
    else if (a == "--sender-samples") o.senderSamples = cli::onOff(a, value());
    else if (a == "--seed") o.seed = number<uint32_t>(a, value(), 0, 0xffffffffu);
    else if (a == "--jobs") o.jobs = number<unsigned>(a, value(), 1, 1024);
    else if (a == "--out") {
      o.out = value();
      if (o.out.empty()) throw Error("--out: empty path");
    } else if (a == "--force") o.force = true;
    else throw Error("unknown option " + a + " (see --help)");
  }
  if (o.patches && o.patchSize) throw Error("--patches and --patch-size: give one of them");
  return o;
}

}  // namespace bounce::bakeapp
