#pragma once
// A bake: everything the GI passes need for one scene and one set of parameters - patches,
// form factors and the (compressed) multi-bounce transport matrix - and the bake itself:
// source scene -> patch size -> render mesh -> patches -> form factors -> matrix -> blocks.
#include <string>
#include <utility>
#include <vector>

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
};

struct Bake {
  BakeParams params;
  uint64_t sceneHash = 0;  // scene::hashScene of the source scene
  PatchSet patches;
  SparseMatrix formFactors;
  FormFactorStats formFactorStats;
  CompressedMatrix matrix;  // compression != None
  DenseRGB dense;           // compression == None
  std::vector<std::pair<std::string, double>> stageSeconds;  // "patches", "form factors", ...
};

// Bakes `source`; also returns the render mesh forward shading must draw (renderScene).
Bake bakeScene(const scene::Scene& source, const BakeParams& params, scene::Scene* renderScene,
               const Progress& progress = {});

}  // namespace bounce::bake
