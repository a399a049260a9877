#include "apps/walkthrough/options.h"

#include <charconv>
#include <cmath>

#include "apps/common/cli.h"
#include "engine/error.h"

namespace bounce::walkthrough {
using cli::number;

const char* usage() {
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
                       frame, blended over frames), off (no bake, no GI passes)
  --bake FILE          bake file (default bake/<scene name>.bounce-bake); made when missing,
                       stale or corrupt, reused otherwise
  --rebake             bake even if the file is valid
  --patches N          target patch count (default 1024)   --patch-size S  patch size instead
  --rays N             form-factor rays per patch (default 1024)
  --vertex-gather R    rays per render vertex of the vertex gather, 16..1023 (default 0: none,
                       the vertices blend the patches' irradiance)
  --bounces K|inf      bounces in the matrix, 1..16 or inf (default inf)
  --compression C      matrix storage: block16 (default), block8 or none (dense fp32)
  --drop-budget F      largest share of a patch's light that dropped near-empty blocks may
                       carry, 0..0.05 (default 0: every block is kept; see README)
  --first-bounce M     auto (default), separate or in-matrix: whether the compressed matrix
                       leaves the first bounce to an exact gather over F's non-zeros (auto:
                       where they weigh at most a quarter of the blocks; see README)
  --sender-samples S   on (default) or off: where the first bounce is outside the matrix,
                       gather it over the senders' injection samples or their patches' mean
  --iterative-bounces K  bounces per frame of --gi iterative[-sparse] (default 3)
  --samples Q          samples per patch per frame of --gi temporal, 1..256 (default 32)
  --blend W            history weight of --gi temporal, 0..0.999 (default 0.9): the estimate
                       settles over 1/(1-W) frames after a light change, then GI stops
  --jobs N             bake threads (default: all cores)
  --device N           Vulkan device index (see --list-devices); default: prefer a discrete GPU
  --list-devices       list Vulkan devices and exit
  --validation         enable the Vulkan validation layer (messages go to stderr; the
                       default in Debug builds, where --no-validation turns it off)
  --help               this text

window keys: W A S D move, Q E down/up, Shift faster, right mouse button + drag to look,
             I toggle indirect light, L / Shift+L move the lights, + / - exposure, Esc quit
)";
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
    else if (a == "--scene") o.scene = value();
    else if (a == "--headless") o.headless = true;
    else if (a == "--size") {
      const std::string& v = value();
      const size_t x = v.find('x');
      if (x == std::string::npos) throw Error("--size " + v + ": expected WxH, e.g. 1920x1080");
      o.width = number<uint32_t>("--size", v.substr(0, x), 1, 16384);
      o.height = number<uint32_t>("--size", v.substr(x + 1), 1, 16384);
    } else if (a == "--frames") o.frames = number<uint64_t>(a, value(), 1, 100000000);
    else if (a == "--camera-path") o.cameraPath = value();
    else if (a == "--out") o.outDir = value();
    else if (a == "--hdr-format") {
      o.hdrFormat = value();
      if (o.hdrFormat != "exr" && o.hdrFormat != "pfm") throw Error("--hdr-format " + o.hdrFormat + ": use exr or pfm");
    } else if (a == "--profile") o.profile = value();
    else if (a == "--dump-graph") o.graphDot = value();
    else if (a == "--exposure") o.exposure = number<float>(a, value(), -40.0f, 40.0f);
    else if (a == "--view") o.view = value();
    else if (a == "--no-indirect") o.indirect = false;
    else if (a == "--shadow-size") {
      const std::string& v = value();
      const size_t c = v.find(',');
      if (c == std::string::npos) throw Error("--shadow-size " + v + ": expected CUBE,MAP, e.g. 1024,2048");
      o.shadowCubeSize = number<uint32_t>(a, v.substr(0, c), 16, 8192);
      o.shadowMapSize = number<uint32_t>(a, v.substr(c + 1), 16, 16384);
    } else if (a == "--device") o.device = number<int>(a, value(), 0, 64);
    else if (a == "--list-devices") o.listDevices = true;
    else if (a == "--validation") o.validation = true;
    else if (a == "--no-validation") o.validation = false;
    else if (a == "--test-window-events") o.testWindowEvents = true;
    else if (a == "--gi") {
      o.gi = value();
      if (o.gi != "auto" && o.gi != "multibounce" && o.gi != "iterative" && o.gi != "iterative-sparse" &&
          o.gi != "temporal" && o.gi != "off")
        throw Error("--gi " + o.gi + ": use auto, multibounce, iterative, iterative-sparse, temporal or off");
    } else if (a == "--bake") o.bakeFile = value();
    else if (a == "--rebake") o.rebake = true;
    else if (a == "--patches") o.patches = number<uint32_t>(a, value(), 1, 1000000);
    else if (a == "--patch-size") o.patchSize = number<float>(a, value(), 1e-30f, 1e30f);
    else if (a == "--rays") o.rays = number<uint32_t>(a, value(), 16, 1u << 20);
    else if (a == "--vertex-gather") o.vertexGather = cli::vertexGatherRays(a, value());
    else if (a == "--bounces") {
      const std::string& v = value();
      o.bounces = v == "inf" ? -1 : number<int>(a, v, 1, 16);
    } else if (a == "--compression") {
      o.compression = value();
      if (o.compression != "none" && o.compression != "block8" && o.compression != "block16")
        throw Error("--compression " + o.compression + ": use block16, block8 or none");
    } else if (a == "--drop-budget") o.dropBudget = cli::dropBudget(a, value());
    else if (a == "--first-bounce") o.firstBounce = cli::firstBounce(a, value());
    else if (a == "--sender-samples") o.senderSamples = cli::onOff(a, value());
    else if (a == "--iterative-bounces") o.iterativeBounces = number<int>(a, value(), 1, 16);
    else if (a == "--samples") o.samples = number<uint32_t>(a, value(), 1, 256);
    else if (a == "--blend") o.blend = number<float>(a, value(), 0.0f, 0.999f);
    else if (a == "--jobs") o.jobs = number<unsigned>(a, value(), 1, 1024);
    else throw Error("unknown option " + a + " (see --help)");
  }
  return o;
}

}  // namespace bounce::walkthrough
