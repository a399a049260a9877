// One chunk's rows for the store's bake (store_bake_rows.h).
#include "engine/local/store_bake_rows.h"

#include <cmath>
#include <optional>
#include <string>

#include "engine/bake/ray_scene.h"
#include "engine/bake/ray_tracer.h"
#include "engine/error.h"

namespace bounce::local::detail {

using namespace bake::rays;

namespace {
constexpr uint32_t kMinRays = 16, kMaxRays = 1u << 20;  // as computeFormFactors accepts
}  // namespace

struct StoreRowTracer::State {
  const scene::Scene& scene;
  const bake::PatchSet& patches;
  bake::FormFactorOptions options;
  RayScene rays;
  std::optional<Tracer> tracer;
};

StoreRowTracer::StoreRowTracer(const scene::Scene& renderScene, const bake::PatchSet& patches,
                               const bake::FormFactorOptions& options) {
  // The checks of computeFormFactors' options; the patch set is buildPatches' own, consistent
  // with the mesh by construction.
  if (options.raysPerPatch < kMinRays || options.raysPerPatch > kMaxRays)
    throw Error("patch store: " + std::to_string(options.raysPerPatch) + " rays per patch is outside " +
                std::to_string(kMinRays) + ".." + std::to_string(kMaxRays));
  if (options.jobs > 4096) throw Error("patch store: jobs " + std::to_string(options.jobs) + " is absurd");
  const uint64_t N = patches.size(), S = patches.samplesPerPatch;
  if (N == 0) throw Error("patch store: no patches");
  if (S == 0 || patches.samples.size() != N * S || N * S > kPatchMask)
    throw Error("patch store: " + std::to_string(patches.samples.size()) + " samples for " + std::to_string(N) +
                " patches of " + std::to_string(S));
  state_.reset(new State{renderScene, patches, options, {}, std::nullopt});
  buildRayScene(renderScene, patches, state_->rays);
  Tracer tracer{renderScene, patches, state_->options, state_->rays.rtc.get(), state_->rays.hitInfoById};
  tracer.senderSamples = true;
  state_->tracer.emplace(tracer);
}

StoreRowTracer::~StoreRowTracer() = default;

void StoreRowTracer::trace(uint32_t first, uint32_t count, const bake::Progress& progress, ChunkRows& out) const {
  const State& s = *state_;
  const uint32_t N = uint32_t(s.patches.size()), S = s.patches.samplesPerPatch;
  bake::Progress cancelOnly;
  cancelOnly.cancel = progress.cancel;
  const Tracer& tracer = *s.tracer;
  out.sender = traceRows(count, N * S, N * S, s.options.jobs, "form factors", cancelOnly,
                         [&](uint32_t r, Scratch& sc, RowBlock& block) { tracer.tracePatch(first + r, sc, block); });
  checkDevice(s.rays.device.get(), "tracing");
  out.formFactors = formFactorsFromSenderRows(out.sender, S, N, s.options.raysPerPatch);
}

bake::SparseMatrix formFactorsFromSenderRows(const bake::SparseMatrix& sender, uint32_t S, uint32_t patches,
                                             uint32_t R) {
  bake::SparseMatrix F;
  F.rows = sender.rows;
  F.cols = patches;
  F.rowStart.assign(size_t(sender.rows) + 1, 0);
  F.column.reserve(sender.value.size());
  F.value.reserve(sender.value.size());
  for (uint32_t r = 0; r < sender.rows; ++r) {
    uint32_t patch = UINT32_MAX;
    uint64_t rays = 0;
    auto emit = [&] {
      if (patch != UINT32_MAX) {
        F.column.push_back(patch);
        F.value.push_back(float(double(rays) / double(R)));  // Tracer::emitRow's division
      }
    };
    for (uint64_t k = sender.rowStart[r]; k < sender.rowStart[r + 1]; ++k) {
      // value = float(c / R) with c <= R <= 2^20: |value R - c| <= c 2^-24 < 1/2, so c is exact.
      const float value = sender.value[k];
      const uint64_t c = uint64_t(std::llround(double(value) * double(R)));
      if (float(double(c) / double(R)) != value)
        throw Error("patch store: sender-sample value " + std::to_string(value) + " of row " + std::to_string(r) +
                    " is not a ray count over " + std::to_string(R));
      const uint32_t j = sender.column[k] / S;
      if (j != patch) {
        emit();
        patch = j;
        rays = 0;
      }
      rays += c;
    }
    emit();
    F.rowStart[r + 1] = F.value.size();
  }
  return F;
}

}  // namespace bounce::local::detail
