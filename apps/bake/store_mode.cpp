// bake --store FILE (store_mode.h): check an existing store in full, else bake one out of core
// and print what it holds.
#include "apps/bake/store_mode.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include "apps/bake/console.h"
#include "apps/common/app_main.h"
#include "engine/bake/refine.h"
#include "engine/error.h"
#include "engine/local/patch_store.h"
#include "engine/local/store_bake.h"

namespace bounce::bakeapp {
namespace {

namespace fs = std::filesystem;

constexpr const char* kInterrupted = "interrupted: no store written (an existing file is untouched)";

void printCounts(uint32_t patches, float patchSize, const bake::PatchOptions& asked, uint32_t samples,
                 uint32_t triangles, uint32_t vertices, const scene::Scene& source) {
  char request[64];
  if (asked.patchSize > 0) std::snprintf(request, sizeof request, "size %.6g", asked.patchSize);
  else std::snprintf(request, sizeof request, "%u patches", asked.targetCount);
  std::printf("patches       %u (patch size %.6g, asked %s), %u light samples each\n", patches, patchSize, request,
              samples);
  std::printf("render mesh   %u triangles, %u vertices (source %zu triangles)\n", triangles, vertices,
              source.triangleCount());
}

void printRows(uint64_t fNonZeros, uint64_t senderNonZeros, uint32_t patches, uint32_t samples,
               const bake::FormFactorOptions& rays) {
  std::printf("form factors  %llu non-zeros (%.1f per row), %llu rays (%u per patch, seed %u)\n",
              (unsigned long long)fNonZeros, double(fNonZeros) / patches,
              (unsigned long long)(uint64_t(patches) * rays.raysPerPatch), rays.raysPerPatch, rays.seed);
  std::printf("sender samples %llu non-zeros over %u samples per patch\n", (unsigned long long)senderNonZeros,
              samples);
}

void printChunks(uint32_t chunks, uint32_t perChunk, uint64_t bytes) {
  std::printf("chunks        %u of %u patches\n", chunks, perChunk);
  std::printf("store         %llu bytes (%s)\n", (unsigned long long)bytes, mib(bytes).c_str());
}

// A store that opens, passes every chunk's check and fits the scene's render mesh: kept.
bool reuse(const Options& o, const local::StoreParams& params, const scene::Scene& source) {
  const std::string name = o.store.string();
  local::StoreOpenResult r = local::PatchStore::open(o.store, scene::hashScene(source), params);
  if (r.state != local::StoreState::Ok) {
    std::printf("%s%s\n", r.message.c_str(), r.state == local::StoreState::Missing ? ", baking" : ", rebaking");
    return false;
  }
  const local::PatchStore& s = *r.store;
  if (std::string problem = s.checkAll(); !problem.empty()) {
    std::printf("%s: corrupt (%s), rebaking\n", name.c_str(), problem.c_str());
    return false;
  }
  if (std::string m = s.renderMeshMismatch(bake::refineScene(source, s.patchSize())); !m.empty()) {
    std::printf("%s: stale (%s), rebaking\n", name.c_str(), m.c_str());  // another build of the refinement
    return false;
  }
  std::printf("%s: valid, a patch store for this scene and these parameters (--force bakes anew)\n", name.c_str());
  printCounts(s.patchCount(), s.patchSize(), s.params().patches, s.samplesPerPatch(), s.renderTriangleCount(),
              s.renderVertexCount(), source);
  printRows(s.formFactorNonZeros(), s.senderNonZeros(), s.patchCount(), s.samplesPerPatch(), s.params().formFactors);
  printChunks(s.chunkCount(), s.patchesPerChunk(), s.fileBytes());
  return true;
}

}  // namespace

int runStoreMode(const Options& o, const scene::Scene& source) {
  const std::string name = o.store.string();
  const local::StoreParams params{o.params.patches, o.params.formFactors};
  if (o.force) std::printf("%s: --force, baking\n", name.c_str());
  else if (reuse(o, params, source)) return cli::kExitOk;
  std::fflush(stdout);

  std::error_code ec;
  if (o.store.has_parent_path()) {
    fs::create_directories(o.store.parent_path(), ec);
    if (ec) throw Error(name + ": cannot create its folder (" + ec.message() + ")");
  }
  local::StoreBakeOptions options;
  options.jobs = o.params.formFactors.jobs;
  const auto start = std::chrono::steady_clock::now();
  local::StoreBakeStats st;
  if (!runInterruptible([&](const bake::Progress& p) { st = local::bakeStore(source, params, o.store, options, p); },
                        kInterrupted))
    return cli::kExitInterrupted;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  printCounts(st.patches, st.patchSize, params.patches, st.samplesPerPatch, st.renderTriangles, st.renderVertices,
              source);
  printRows(st.formFactorNonZeros, st.senderNonZeros, st.patches, st.samplesPerPatch, params.formFactors);
  std::printf("row sums      min %.4f  mean %.4f  max %.4f\n", st.rowSumMin, st.rowSumMean, st.rowSumMax);
  printChunks(st.chunks, st.patchesPerChunk, st.bytes);
  printStages(st.stageSeconds);
  std::printf("wrote %s (%s) after %.2f s\n", name.c_str(), mib(st.bytes).c_str(), seconds);
  return cli::kExitOk;
}

}  // namespace bounce::bakeapp
