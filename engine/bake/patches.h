#pragma once
// Patches: the scene cut into pieces of about one target size, the unknowns of radiosity.
//
// 1. refineScene(): the render mesh. Triangles longer than the patch size are refined
//    (OpenSubdiv Far, bilinear scheme, uniform level per triangle so that every edge ends up
//    at most about the patch size); smaller triangles are kept. Materials, primitive ranges,
//    uv and normals are carried over (interpolated). Forward shading draws this mesh.
// 2. buildPatches(): groups the render mesh's triangles into patches - triangles of one
//    connected surface (shared vertices), similar normal, in one cell of a grid of the patch
//    size - and merges slivers into a neighbour. Each patch has area, centre, normal, mean
//    albedo (base colour times texture averaged over its area), emission, its triangles,
//    stratified sample points (for light injection) and, for every render vertex, up to 4
//    patches with weights (smooth interpolation that never crosses between surfaces that do
//    not share vertices or face different ways).
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/progress.h"
#include "engine/scene/scene.h"

namespace bounce::bake {

struct PatchOptions {
  float patchSize = 0;          // scene units; 0: derived from targetCount
  uint32_t targetCount = 1024;  // used when patchSize == 0 (the result is within about 30 %)
  uint32_t samplesPerPatch = 8; // light-injection points per patch (1..64)
};

struct Patch {
  glm::vec3 centre{0};  // area-weighted centroid of its triangles
  float area = 0;       // > 0
  glm::vec3 normal{0, 1, 0};  // unit, area-weighted
  uint32_t material = 0;      // of the largest part
  glm::vec3 albedo{0};        // mean linear albedo over the patch, in [0,1]
  uint32_t firstTriangle = 0; // into PatchSet::triangles
  glm::vec3 emission{0};      // emitted radiosity pi * L_e (W/m^2-like), 0 for area-light emitters
  uint32_t triangleCount = 0;
};

// A render-mesh triangle (index into renderScene.indices / 3) that belongs to a patch.
using TriangleIndex = uint32_t;

struct PatchSample {
  glm::vec3 position{0};
  glm::vec3 normal{0, 1, 0};
};

struct VertexPatchWeights {
  uint32_t patch[4] = {0, 0, 0, 0};
  float weight[4] = {0, 0, 0, 0};  // sum 1 (unused slots 0)
};

struct PatchSet {
  float patchSize = 0;                     // the size used
  std::vector<Patch> patches;
  std::vector<TriangleIndex> triangles;    // grouped by patch (Patch::firstTriangle/triangleCount)
  std::vector<uint32_t> trianglePatch;     // render triangle -> patch
  std::vector<PatchSample> samples;        // samplesPerPatch per patch, patch-major
  uint32_t samplesPerPatch = 0;
  std::vector<VertexPatchWeights> vertexWeights;  // one per render-scene vertex

  size_t size() const { return patches.size(); }
};

// The patch size for a target count: sqrt(total area / count) (area of non-degenerate
// triangles). Throws bounce::Error for a scene without area or an absurd count (0 or > 1e6).
float patchSizeForCount(const scene::Scene& scene, uint32_t targetCount);

// The render mesh for a patch size (see above). Deterministic. Throws bounce::Error if the
// patch size is not finite and > 0, or the refined mesh would exceed 2^31 indices.
scene::Scene refineScene(const scene::Scene& scene, float patchSize, const Progress& progress = {});

// Patches of a render mesh made by refineScene(renderScene-source, patchSize).
PatchSet buildPatches(const scene::Scene& renderScene, float patchSize, const PatchOptions& options,
                      const Progress& progress = {});

}  // namespace bounce::bake
