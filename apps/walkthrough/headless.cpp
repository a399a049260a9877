#include <cstdio>

#include "apps/common/clock.h"
#include "apps/walkthrough/frame_loop.h"
#include "engine/camera/scene_view.h"
#include "engine/image/image_io.h"

namespace bounce::walkthrough {

void recordProfile(FrameLoop& loop, uint64_t frame, double cpuStartMs) {
  loop.profiler.beginFrame(frame, cpuStartMs);
  double end = 0;
  for (const fg::PassTiming& t : loop.renderer.timings()) {
    loop.profiler.addPass(t.name, t.startMs, t.durationMs);
    end = std::max(end, t.startMs + t.durationMs);
  }
  loop.profiler.endFrame(end);
}

void renderHeadless(FrameLoop& loop) {
  const Options& o = loop.o;
  passes::FrameParams& params = loop.params;
  passes::FrameImages images;
  const uint64_t frames = o.frames.value_or(8);
  uint64_t frame = 0;
  for (; frame < frames && !loop.interrupted; ++frame) {
    const double t = loop.path ? loop.path->timeAtFrame(frame, frames) : 0.0;
    if (loop.path) params.camera = loop.path->evaluateAtFrame(frame, frames);
    params.lights = camera::lightsAt(loop.baseLights, loop.path, t);
    const double cpuStart = cli::nowMs();
    images = loop.renderer.renderOffscreen(params, loop.extent, /*readHdr=*/frame + 1 == frames);
    recordProfile(loop, frame, cpuStart);
    std::fprintf(stderr, "\rframe %llu/%llu", (unsigned long long)(frame + 1), (unsigned long long)frames);
  }
  std::fprintf(stderr, "\n");
  if (loop.interrupted) std::fprintf(stderr, "interrupted after %llu frames\n", (unsigned long long)frame);
  if (frame == 0) return;
  if (images.hdr.width == 0) images = loop.renderer.renderOffscreen(params, loop.extent, true);
  std::filesystem::create_directories(o.outDir);
  image::writePng(o.outDir / "walkthrough.png", images.display);
  image::writeHdr(o.outDir / ("walkthrough." + o.hdrFormat), images.hdr);
  std::printf("wrote %s and walkthrough.%s\n", (o.outDir / "walkthrough.png").string().c_str(), o.hdrFormat.c_str());
}

}  // namespace bounce::walkthrough
