#pragma once
// A bake: everything the GI passes need for one scene and one set of parameters - patches,
// form factors, the (compressed) multi-bounce transport matrix and its alias tables - and the
// bake itself: source scene -> patch size -> render mesh -> patches -> form factors -> matrix
// -> blocks -> alias tables (and, when asked, the vertex gather: form_factors.h) (temporal radiosity samples the blocks' rows through them).
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "engine/bake/alias_table.h"
#include "engine/bake/compression.h"
#include "engine/bake/form_factors.h"
#include "engine/bake/patches.h"
#include "engine/bake/transport.h"

namespace bounce::bake {

struct BakeParams {
  PatchOptions patches;
  FormFactorOptions formFactors;  // jobs is not part of a bake's identity
  int bounces = kInfiniteBounces;
  Compression compression = Compression::Block16;
  // Largest share of a receiver's light the compression may drop with near-empty blocks
  // (compression.h); 0 keeps every non-zero block. Part of the bake's identity.
  float dropBudget = float(kDefaultDropBudget);
  // Whether the compressed matrix leaves the first bounce to an exact gather over F's
  // non-zeros (compression.h, FirstBounce). Part of the bake's identity.
  FirstBounce firstBounce = FirstBounce::Auto;
  // Where the first bounce is outside the matrix: gather it from the senders' injection samples
  // (form_factors.h, computeSenderSampleFormFactors) instead of their patches' mean radiosity.
  // Part of the bake's identity.
  bool senderSamples = true;
  VertexGatherOptions vertexGather;  // rays 0: none; seed and jobs: formFactors' are used
};

struct Bake {
  BakeParams params;
  uint64_t sceneHash = 0;  // scene::hashScene of the source scene
  PatchSet patches;
  SparseMatrix formFactors;
  FormFactorStats formFactorStats;
  CompressedMatrix matrix;  // compression != None
  RowAliasTables aliasTables;  // compression != None: the two-level tables over `matrix`
  DenseRGB dense;           // compression == None
  SparseMatrix vertexGather;  // params.vertexGather.rays > 0: render vertices x patches (form_factors.h)
  // matrix.firstBounceSeparate and params.senderSamples: patches x (patch, sample) columns
  SparseMatrix senderFormFactors;
  std::vector<std::pair<std::string, double>> stageSeconds;  // "patches", "form factors", ...
};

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
