#pragma once
// The local matrix's records (method "local", docs/bench-records.md): per patch target and ray
// count a scene-wide store (cached beside the references), and per local budget and ops
// budget a walk along the scene's camera path with the local-matrix GI chain: GPU times of the
// GI frames, GPU memory, the updates' cost against a fresh factorization of the same set, the
// drift, how many frames a patch that came into range waited for the set (stream lag), the
// frames whose preparation waited (stalls), and SSIM against path-traced references at
// sampled frames of the walk - beside, with --local-global-patches, the global matrix's at
// the same frames.
#include <string>

#include "apps/bench/scene_run.h"

namespace bounce::bench {

void sweepLocal(SceneRun& s, const std::string& name);

}  // namespace bounce::bench
