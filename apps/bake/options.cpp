#include "apps/bake/options.h"

#include "apps/common/args.h"
#include "apps/common/bake_flags.h"
#include "engine/error.h"

namespace bounce::bakeapp {

std::string usage() {
  return R"(bake - precompute bounce's radiosity for a scene: patches, form factors, the
multi-bounce transport matrix and its compression, written to one bake file

usage: bake [options]
  --scene PATH|cornell-box  glTF 2.0 scene (default: the built-in Cornell Box)
)" + cli::bakeFlagsHelp() +
         R"(  --out FILE           bake file (default: bake/<scene file name>.bounce-bake)
  --store FILE         write the scene-wide patch store of the local matrix instead (patches,
                       every patch's form-factor and sender-sample rows, in checksummed chunks;
                       baked out of core); takes --patches, --patch-size, --rays, --samples,
                       --seed and --jobs; a valid FILE is kept
  --force              bake even if FILE is a valid bake for this scene and parameters
  --help               this text

The walkthrough's defaults ask for the same bake, so it loads this file. Ctrl-C stops the
bake without writing anything (exit code 130); bad input exits with code 2.
)";
}

namespace {

// The shared flags a patch store has no use for (it holds rows of F, not a transport matrix).
constexpr struct {
  unsigned bit;
  const char* name;
} kNotForStores[] = {
    {cli::kVertexGatherFlag, "--vertex-gather"}, {cli::kBouncesFlag, "--bounces"},
    {cli::kCompressionFlag, "--compression"},    {cli::kDropBudgetFlag, "--drop-budget"},
    {cli::kFirstBounceFlag, "--first-bounce"},   {cli::kSenderSamplesFlag, "--sender-samples"},
};

}  // namespace

Options parseOptions(const std::vector<std::string>& args) {
  Options o;
  cli::BakeFlags flags;
  cli::parseFlags(args, [&](cli::Args& a) {
    if (cli::parseBakeFlag(a, flags)) return true;
    if (a.isHelp()) o.help = true;
    else if (a.is("--scene")) {
      o.scene = a.value();
      if (o.scene.empty()) throw Error("--scene: empty path");
    } else if (a.is("--out")) {
      o.out = a.value();
      if (o.out.empty()) throw Error("--out: empty path");
    } else if (a.is("--store")) {
      o.store = a.value();
      if (o.store.empty()) throw Error("--store: empty path");
    } else if (a.is("--force")) o.force = true;
    else return false;
    return true;
  });
  o.params = cli::bakeParams(flags);
  if (!o.store.empty()) {
    if (!o.out.empty()) throw Error("--store and --out: a patch store or a bake file, not both");
    for (const auto& f : kNotForStores)
      if (flags.given & f.bit) throw Error(std::string(f.name) + " does not apply to --store (a patch store holds F's rows)");
  }
  return o;
}

}  // namespace bounce::bakeapp
