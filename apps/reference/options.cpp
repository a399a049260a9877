#include "apps/reference/options.h"

#include "apps/common/args.h"
#include "apps/common/cli.h"
#include "engine/error.h"

namespace bounce::reference {

std::string usage() {
  return R"(reference - path-traced ground truth of a bounce scene (Embree, CPU)

usage: reference [options]
  --scene PATH|cornell-box  glTF 2.0 scene (.gltf/.glb); default: the built-in Cornell Box
  --size WxH           image size, up to 16384x16384 (default 512x512 for a square camera,
                       else 1280x720)
  --spp N              samples (paths) per pixel, 1..1000000 (default 256)
  --bounces N          bounces after the first hit, 0..1024 (default 32; 0: direct light only;
                       Russian roulette ends most paths long before)
  --seed N             random seed (default 1); the images depend on it, not on --jobs
  --first-sample N     index of the first sample (default 0): --first-sample 256 --spp 768
                       continues a 256-spp render to 1024 (average the two weighted by spp)
  --jobs N             threads (default: all cores)
  --jitter             jitter camera rays over each pixel (antialiased); default: through
                       pixel centres like the engine's rasteriser
  --camera-path FILE   camera (and light) keyframes, as walkthrough reads them; with
  --frame N --frames N   the pose of frame N of N (default: the last of 8, the frame a
                       headless walkthrough run writes)
  --out DIR            output folder (default: out): reference.exr, reference_direct.exr,
                       reference_indirect.exr (linear HDR), the same as .png through the
                       engine's display transform, and reference.json (settings, timings)
  --view NAME          OpenColorIO view of the PNGs: Standard, ACES or Raw (default Standard)
  --exposure EV        exposure of the PNGs in stops (default 0)
  --quiet              no progress bar
  --help               this text

Ctrl-C stops after the current pass and writes the images of the completed passes (exit 130).
Bad options exit 2, a scene or camera path that cannot be read exits 1.
)";
}

Options parseOptions(const std::vector<std::string>& args) {
  Options o;
  cli::parseFlags(args, [&](cli::Args& a) {
    if (a.isHelp()) o.help = true;
    else if (a.is("--scene")) {
      const std::string& v = a.value();
      o.scene = v == "cornell-box" ? std::filesystem::path() : std::filesystem::path(v);
      if (v.empty()) throw Error("--scene: empty path");
    } else if (a.is("--size")) {
      const cli::Size size = cli::imageSize(a.flag(), a.value());
      o.width = size.width;
      o.height = size.height;
    } else if (a.is("--spp")) o.spp = a.number<uint32_t>(1, 1000000);
    else if (a.is("--bounces")) o.bounces = a.number<uint32_t>(0, 1024);
    else if (a.is("--seed")) o.seed = a.number<uint64_t>(0, ~0ull);
    else if (a.is("--first-sample")) o.firstSample = a.number<uint32_t>(0, 1u << 30);
    else if (a.is("--jobs")) o.jobs = a.number<uint32_t>(1, 1024);
    else if (a.is("--jitter")) o.jitter = true;
    else if (a.is("--camera-path")) o.cameraPath = a.value();
    else if (a.is("--frame")) o.frame = a.number<uint64_t>(0, 100000000);
    else if (a.is("--frames")) o.frames = a.number<uint64_t>(1, 100000000);
    else if (a.is("--out")) o.outDir = a.value();
    else if (a.is("--view")) {
      o.view = a.value();
      if (o.view != "Standard" && o.view != "ACES" && o.view != "Raw")
        throw Error("--view " + o.view + ": use Standard, ACES or Raw");
    } else if (a.is("--exposure")) o.exposure = a.number<float>(-40.0f, 40.0f);
    else if (a.is("--quiet")) o.quiet = true;
    else return false;
    return true;
  });
  if (o.frame && *o.frame >= o.frames)
    throw Error("--frame " + std::to_string(*o.frame) + ": must be below --frames " + std::to_string(o.frames));
  if ((o.frame || o.frames != 8) && o.cameraPath.empty()) throw Error("--frame/--frames need --camera-path");
  if (o.outDir.empty()) throw Error("--out: empty path");
  return o;
}

}  // namespace bounce::reference
