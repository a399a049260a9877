// bench: the accuracy-vs-time sweep of bounce's GI methods. For each scene, each patch count
// and rays-per-patch, each method and its knobs (bounces K, compression, ...) it records
// (docs/bench-records.md): the GPU time per frame of the GI passes and of the whole frame,
// each pass, GI memory, bake time per stage, the compressed matrix's error against the
// uncompressed one, and - against a path-traced reference cached on disk - SSIM, PSNR and
// relative MSE of the full and the indirect-only image. It writes JSON, CSV and (with
// --report) an HTML report. All configurations of one scene share one device, one reference
// and one set of patches per count, so their ratios are comparable.
#include <csignal>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "apps/bench/measure.h"
#include "apps/bench/options.h"
#include "apps/bench/records.h"
#include "apps/bench/sweep.h"
#include "apps/common/app_main.h"
#include "apps/common/progress_bar.h"
#include "engine/vk/context.h"

using namespace bounce;
using namespace bounce::bench;

namespace {

int run(const Options& o) {
  vk::ContextOptions copts;
  vk::Context ctx(copts);
  std::printf("device: %s\n", ctx.deviceDescription().c_str());
  nlohmann::json out = newDocument(ctx);

  cli::ProgressBar bar(stderr);  // stages report from worker threads: the bar is thread-safe
  bake::Progress progress;
  progress.report = [&bar](const std::string& stage, double f) { bar.report(stage, f); };
  progress.cancel = &g_interrupted;
  for (const std::string& name : o.scenes) sweepScene(ctx, o, name, out, bar, progress);
  save(o, out);
  std::printf("wrote %s and %s", o.jsonPath.c_str(), o.csvPath.c_str());
  if (!o.reportDir.empty()) std::printf(" and %s/index.html", o.reportDir.c_str());
  std::printf("\n");
  return cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a sweep's log shows each record as it is measured
  std::signal(SIGINT, [](int) { g_interrupted = true; });
  const cli::App app{"bench", usage(), "\nbench: interrupted (records measured so far are in the JSON file)"};
  return cli::appMain(app, argc, argv, parseOptions, run);
}
