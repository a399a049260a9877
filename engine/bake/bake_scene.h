#pragma once
// Making a bake (bake.h): source scene -> patch size -> render mesh -> patches -> form factors
// [-> vertex gather] -> transport matrix -> blocks [-> sender samples] -> alias tables, each
// stage timed; and reusing one from its bake file (bake_file.h) when it is still valid.
#include <filesystem>
#include <string>

#include "engine/bake/bake.h"

namespace bounce::bake {

// Bakes `source`; also returns the render mesh forward shading must draw (renderScene).
Bake bakeScene(const scene::Scene& source, const BakeParams& params, scene::Scene* renderScene,
               const Progress& progress = {});

// The render mesh of a bake made (or loaded) for `source`: refineScene() with the bake's
// patch size. Throws bounce::Error if it does not match the bake (vertex or triangle count),
// i.e. the bake belongs to another scene or another build of the refinement.
scene::Scene renderSceneFor(const scene::Scene& source, const Bake& bake);

// The bake at `path` if it is valid for this scene and these parameters (and `force` is
// false), else a new bake written to `path` (its folder is created). What happened goes to
// *log as lines - "<path>: loaded", "<path>: stale (<what differs>), rebaking",
// "<path>: corrupt (<problem>), rebaking", "<path>: not found, baking", "wrote <path>" - or to
// stderr when log is null. A bake that cannot be written is still returned (with a
// "warning: ..." line). renderScene (optional) receives the bake's render mesh.
// Throws bounce::Error when baking fails, bake::Cancelled when cancelled.
Bake loadOrBake(const std::filesystem::path& path, const scene::Scene& source, const BakeParams& params,
                scene::Scene* renderScene = nullptr, const Progress& progress = {}, std::string* log = nullptr,
                bool force = false);

}  // namespace bounce::bake
