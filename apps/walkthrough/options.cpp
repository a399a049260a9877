#include "apps/walkthrough/options.h"

#include <algorithm>
#include <iterator>

#include "apps/common/args.h"
#include "apps/common/bake_flags.h"
#include "apps/common/cli.h"
#include "engine/error.h"

namespace bounce::walkthrough {
namespace {

// The shared bake flags the walkthrough takes: its --samples is its temporal method's, and its
// bakes keep the default seed.
constexpr unsigned kBakeFlags = cli::kAllBakeFlags & ~(cli::kSamplesFlag | cli::kSeedFlag);

const char* const kGiModes[] = {"auto", "multibounce", "iterative", "iterative-sparse", "temporal", "local", "off"};

}  // namespace

std::string usage() {
  return R"(walkthrough - render a scene with bounce's frame graph

usage: walkthrough [options]
  --scene PATH         glTF 2.0 scene (.gltf/.glb); default: the built-in Cornell Box
  --headless           render offscreen (no window); writes images to --out
  --size WxH           image size, up to 16384x16384 (default 1280x720; square scenes 768x768)
  --frames N           frames to render (default 8 headless, unlimited in a window)
  --camera-path FILE   camera keyframes (content/camera-paths/README.md), spread over the frames
  --out DIR            output folder for walkthrough.png and walkthrough.exr|pfm (default: out)
  --hdr-format F       exr (default) or pfm
  --profile FILE       Chrome trace-event JSON of every pass's GPU time per frame
                       (open in Perfetto or chrome://tracing); a per-pass table prints at exit
  --dump-graph FILE    Graphviz DOT of the last frame's compiled frame graph
  --exposure EV        exposure in stops (default 0)
  --view NAME          OpenColorIO view: Standard, ACES or Raw (default Standard)
  --no-indirect        start with indirect light off (key I toggles it in a window)
  --shadow-size C,M    shadow cube face and 2D map sizes (default 1024,4096)
  --gi MODE            indirect light: auto (default: multibounce, or for finite --bounces
                       iterative-sparse where it reads fewer bytes per frame), multibounce
                       (one gather with the baked multi-bounce matrix), iterative (classic:
                       K products with F per frame), iterative-sparse (the same over F's
                       non-zeros), temporal (Q alias-table samples of the matrix per patch per
                       frame, blended over frames), local (the local matrix: the patches near
                       the camera with their exact operator, streamed from a scene-wide store;
                       auto picks it above 16384 target patches), off (no bake, no GI passes)
  --bake FILE          bake file (default bake/<scene name>.bounce-bake); made when missing,
                       stale or corrupt, reused otherwise
  --rebake             bake even if the file is valid
  --store FILE         --gi local: the scene-wide patch store (default bake/<scene name>.bounce-store);
                       made when missing, stale or corrupt (--rebake: always)
  --local-patches N    --gi local: the local set's budget, 64..16384 (default 4096)
  --local-swaps K      --gi local: patches changed per update of the local operator, 1..4096
                       (default 64)
)" + cli::bakeFlagsHelp(kBakeFlags) +
         R"(  --iterative-bounces K  bounces per frame of --gi iterative[-sparse] (default 3)
  --samples Q          samples per patch per frame of --gi temporal, 1..256 (default 32)
  --blend W            history weight of --gi temporal, 0..0.999 (default 0.9): the estimate
                       settles over 1/(1-W) frames after a light change, then GI stops
  --device N           Vulkan device index (see --list-devices); default: prefer a discrete GPU
  --list-devices       list Vulkan devices and exit
  --validation         enable the Vulkan validation layer (messages go to stderr; the
                       default in Debug builds, where --no-validation turns it off)
  --help               this text

window keys: W A S D move, Q E down/up, Shift faster, right mouse button + drag to look,
             I toggle indirect light, L / Shift+L move the lights, + / - exposure, Esc quit

Ctrl-C stops a headless run after the current frame (the images and the profile are still
written). Bad options exit with code 2, a scene, camera path or device that fails with 1.
)";
}

Options parseOptions(const std::vector<std::string>& args) {
  Options o;
  o.bakeParams = cli::parseWithBakeFlags(args, kBakeFlags, [&](cli::Args& a) {
    if (a.isHelp()) o.help = true;
    else if (a.is("--scene")) o.scene = a.value();
    else if (a.is("--headless")) o.headless = true;
    else if (a.is("--size")) {
      const cli::Size size = cli::imageSize(a.flag(), a.value());
      o.width = size.width;
      o.height = size.height;
    } else if (a.is("--frames")) o.frames = a.number<uint64_t>(1, 100000000);
    else if (a.is("--camera-path")) o.cameraPath = a.value();
    else if (a.is("--out")) o.outDir = a.value();
    else if (a.is("--hdr-format")) {
      o.hdrFormat = a.value();
      if (o.hdrFormat != "exr" && o.hdrFormat != "pfm") throw Error("--hdr-format " + o.hdrFormat + ": use exr or pfm");
    } else if (a.is("--profile")) o.profile = a.value();
    else if (a.is("--dump-graph")) o.graphDot = a.value();
    else if (a.is("--exposure")) o.exposure = a.number<float>(-40.0f, 40.0f);
    else if (a.is("--view")) o.view = a.value();
    else if (a.is("--no-indirect")) o.indirect = false;
    else if (a.is("--shadow-size")) {
      const auto [cube, map] = cli::splitPair(a.flag(), a.value(), ',', "CUBE,MAP, e.g. 1024,2048");
      o.shadowCubeSize = cli::number<uint32_t>(a.flag(), cube, 16, 8192);
      o.shadowMapSize = cli::number<uint32_t>(a.flag(), map, 16, 16384);
    } else if (a.is("--device")) o.device = a.number<int>(0, 64);
    else if (a.is("--list-devices")) o.listDevices = true;
    else if (a.is("--validation")) o.validation = true;
    else if (a.is("--no-validation")) o.validation = false;
    else if (a.is("--test-window-events")) o.testWindowEvents = true;
    else if (a.is("--gi")) {
      o.gi = a.value();
      if (std::find(std::begin(kGiModes), std::end(kGiModes), o.gi) == std::end(kGiModes))
        throw Error("--gi " + o.gi + ": use auto, multibounce, iterative, iterative-sparse, temporal, local or off");
    } else if (a.is("--bake")) o.bakeFile = a.value();
    else if (a.is("--store")) o.storeFile = a.value();
    else if (a.is("--local-patches")) o.localPatches = a.number<uint32_t>(64, 16384);
    else if (a.is("--local-swaps")) o.localSwaps = a.number<uint32_t>(1, 4096);
    else if (a.is("--rebake")) o.rebake = true;
    else if (a.is("--iterative-bounces")) o.iterativeBounces = a.number<int>(1, 16);
    else if (a.is("--samples")) o.samples = a.number<uint32_t>(1, 256);
    else if (a.is("--blend")) o.blend = a.number<float>(0.0f, 0.999f);
    else return false;
    return true;
  });
  return o;
}

}  // namespace bounce::walkthrough
