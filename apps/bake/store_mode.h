#pragma once
// bake --store FILE: the scene-wide patch store (engine/local/store_bake.h) instead of a bake
// file; a valid store for the scene and parameters is kept (--force bakes anew).
#include "apps/bake/options.h"
#include "engine/scene/scene.h"

namespace bounce::bakeapp {

// Returns the exit code (0, or cli::kExitInterrupted after Ctrl-C with nothing written).
int runStoreMode(const Options& options, const scene::Scene& source);

}  // namespace bounce::bakeapp
