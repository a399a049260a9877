// bake: precomputes the radiosity of a scene - patches, form factors, the multi-bounce
// transport matrix and its block compression - and writes the bake file the walkthrough and
// the GI passes load. A valid bake for the same scene and parameters is reused.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include "apps/bake/console.h"
#include "apps/bake/options.h"
#include "apps/bake/store_mode.h"
#include "apps/common/app_main.h"
#include "engine/bake/bake_scene.h"
#include "engine/bake/bake_file.h"
#include "engine/error.h"
#include "engine/scene/scene.h"

using namespace bounce;
using bakeapp::mib;
namespace fs = std::filesystem;

namespace {

constexpr const char* kInterrupted = "interrupted: no bake written (an existing file is untouched)";

void printSummary(const bake::Bake& b, const scene::Scene& source) {
  const bake::PatchSet& ps = b.patches;
  const uint64_t n = ps.size();
  char asked[64];
  if (b.params.patches.patchSize > 0) std::snprintf(asked, sizeof asked, "size %.6g", b.params.patches.patchSize);
  else std::snprintf(asked, sizeof asked, "%u patches", b.params.patches.targetCount);
  std::printf("patches       %llu (patch size %.6g, asked %s), %u light samples each\n", (unsigned long long)n,
              ps.patchSize, asked, ps.samplesPerPatch);
  std::printf("render mesh   %zu triangles, %zu vertices (source %zu triangles)\n", ps.trianglePatch.size(),
              ps.vertexWeights.size(), source.triangleCount());
  const bake::FormFactorStats& st = b.formFactorStats;
  std::printf("form factors  %llu non-zeros (%.2f %% of n^2), %llu rays (%u per patch, seed %u)\n",
              (unsigned long long)b.formFactors.nonZeros(), 100.0 * double(b.formFactors.nonZeros()) / double(n * n),
              (unsigned long long)st.rays, b.params.formFactors.raysPerPatch, b.params.formFactors.seed);
  std::printf("row sums      min %.4f  mean %.4f  max %.4f\n", st.rowSumMin, st.rowSumMean, st.rowSumMax);
  std::printf("reciprocity   error %.4f\n", st.reciprocityError);
  const uint64_t dense = n * n * 3 * sizeof(float);
  const bool compressed = b.params.compression != bake::Compression::None;
  const uint64_t stored =
      compressed ? bake::storedBytes(b.matrix, b.formFactors) : b.dense.bytes();
  std::printf("matrix        %s bounces, dense fp32 RGB %s (%llu bytes), stored %s %s (%llu bytes), %.1fx smaller\n",
              bake::bouncesName(b.params.bounces).c_str(), mib(dense).c_str(), (unsigned long long)dense,
              compressed ? bake::compressionName(b.params.compression).c_str() : "uncompressed", mib(stored).c_str(),
              (unsigned long long)stored, stored ? double(dense) / double(stored) : 0.0);
  if (compressed)
    std::printf("blocks        %llu of %llu stored (%ux%u, drop budget %g)%s\n", (unsigned long long)b.matrix.blockCount(),
                (unsigned long long)b.matrix.blockRows * b.matrix.blockRows, b.matrix.blockSize, b.matrix.blockSize,
                double(b.params.dropBudget),
                !b.matrix.firstBounceSeparate ? ""
                : b.senderFormFactors.rowStart.empty()
                    ? ", first bounce gathered from F's non-zeros (counted in stored)"
                    : ", first bounce gathered over sender samples (F's non-zeros counted in stored)");
  if (!b.senderFormFactors.rowStart.empty())
    std::printf("sender samples %llu non-zeros over %u samples per patch (%s on the GPU, in place of F's)\n",
                (unsigned long long)b.senderFormFactors.nonZeros(), b.patches.samplesPerPatch,
                mib(8 * b.senderFormFactors.nonZeros()).c_str());
  bakeapp::printStages(b.stageSeconds);
}

int run(const bakeapp::Options& o) {
  const bool builtin = o.scene.empty() || o.scene == "cornell-box";
  const fs::path scenePath = builtin ? scene::builtinCornellBoxPath() : o.scene;
  std::error_code ec;
  if (!fs::exists(scenePath, ec)) throw cli::BadInput(scenePath.string() + ": no such scene file");
  scene::Scene source;
  try {
    source = scene::loadScene(scenePath);
  } catch (const Error& e) {
    throw cli::BadInput(e.what());
  }
  const uint64_t hash = scene::hashScene(source);
  std::printf("scene         %s: %zu triangles, %zu lights, hash %016llx\n", scenePath.string().c_str(),
              source.triangleCount(), source.lights.size(), (unsigned long long)hash);

  if (!o.store.empty()) return bakeapp::runStoreMode(o, source);

  const bake::BakeParams& params = o.params;
  const fs::path out = o.out.empty() ? fs::path("bake") / (scenePath.stem().string() + ".bounce-bake") : o.out;
  const std::string name = out.string();

  if (o.force) {
    std::printf("%s: --force, baking\n", name.c_str());
  } else {
    bake::BakeFileResult r = bake::readBakeFile(out, hash, params);
    if (r.state == bake::BakeFileState::Ok) {
      try {
        bake::renderSceneFor(source, *r.bake);  // the same render mesh as when it was baked
        std::printf("%s: reused, a valid bake for this scene and these parameters (--force bakes anew)\n",
                    name.c_str());
        std::printf("(times are those of the original bake)\n");
        printSummary(*r.bake, source);
        return 0;
      } catch (const Error& e) {
        std::printf("%s: stale (%s), rebaking\n", name.c_str(), e.what());
      }
    } else {
      std::printf("%s%s\n", r.message.c_str(), r.state == bake::BakeFileState::Missing ? ", baking" : ", rebaking");
    }
  }
  std::fflush(stdout);

  const auto start = std::chrono::steady_clock::now();
  bake::Bake b;
  if (!bakeapp::runInterruptible([&](const bake::Progress& p) { b = bake::bakeScene(source, params, nullptr, p); },
                                 kInterrupted))
    return cli::kExitInterrupted;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  if (out.has_parent_path()) {
    fs::create_directories(out.parent_path(), ec);
    if (ec) throw Error(name + ": cannot create its folder (" + ec.message() + ")");
  }
  bake::writeBakeFile(out, b);
  printSummary(b, source);
  std::printf("wrote %s (%s) after %.2f s\n", name.c_str(), mib(fs::file_size(out, ec)).c_str(), seconds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return cli::appMain({"bake", bakeapp::usage(), kInterrupted}, argc, argv, bakeapp::parseOptions, run);
}
