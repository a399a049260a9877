#pragma once
// The temporal method's records: for each Q and w of the sweep, on the block16 matrix of the
// largest K, the GI time per frame in its steady state, its accuracy once settled, and, over
// frames at 64x64 (per-patch H does not depend on the image size), the flicker under static
// light, the lag after a light jump and the error along a smoothly moving light.
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "apps/bench/scene_run.h"
#include "engine/bake/bake.h"

namespace bounce::bench {

// `b.matrix` is the block16 matrix whose exact gather at the scene's lights is `exact`; `base`
// holds the record fields of its bake. Builds b's alias tables; appends to s.out["records"].
void sweepTemporal(SceneRun& s, const scene::Scene& render, bake::Bake& b, const std::vector<glm::vec3>& exact,
                   const FrameSet& direct, const nlohmann::json& base);

}  // namespace bounce::bench
