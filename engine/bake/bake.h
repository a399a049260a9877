#pragma once
// A bake: everything the GI passes need for one scene and one set of parameters - patches,
// form factors, the (compressed) multi-bounce transport matrix and its alias tables, the
// vertex gather and the sender samples - as plain data. How one is made, loaded or reused:
// bake_scene.h; how it is stored: bake_file.h.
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

}  // namespace bounce::bake
