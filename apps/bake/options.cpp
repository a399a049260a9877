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
  --force              bake even if FILE is a valid bake for this scene and parameters
  --help               this text

The walkthrough's defaults ask for the same bake, so it loads this file. Ctrl-C stops the
bake without writing anything (exit code 130); bad input exits with code 2.
)";
}

Options parseOptions(const std::vector<std::string>& args) {
  Options o;
  o.params = cli::parseWithBakeFlags(args, cli::kAllBakeFlags, [&](cli::Args& a) {
    if (a.isHelp()) o.help = true;
    else if (a.is("--scene")) {
      o.scene = a.value();
      if (o.scene.empty()) throw Error("--scene: empty path");
    } else if (a.is("--out")) {
      o.out = a.value();
      if (o.out.empty()) throw Error("--out: empty path");
    } else if (a.is("--force")) o.force = true;
    else return false;
    return true;
  });
  return o;
}

}  // namespace bounce::bakeapp
