#pragma once
// Patches: the scene cut into pieces of about one target size, the unknowns of radiosity.
// buildPatches() groups the render mesh's triangles (refine.h: refineScene) into patches -
// triangles of one connected surface (shared vertex positions), similar normal, in one cell
// of a grid of the patch size - and merges slivers into a neighbour. Each patch has area,
// centre, normal, mean albedo (base colour times texture averaged over its area), emission,
// its triangles, stratified sample points (for light injection) and, for every render
// vertex, up to 4 patches with weights (smooth interpolation that never crosses between
// surfaces that do not share vertices or face different ways).
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/progress.h"
#include "engine/bake/refine.h"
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

// Patches of a render mesh made by refineScene(renderScene-source, patchSize):
//  - Surfaces: triangles connected through vertices at bit-identical positions (so uv seams,
//    normal creases and primitive boundaries connect; surfaces that only come close do not).
//  - Groups: (surface, grid cell of patchSize over meshBounds() holding the centroid, own
//    primitive for area lights); within a group, greedy normal clusters (the largest free
//    triangle takes every free one within 20 degrees), so a patch's triangles are within
//    about 40 degrees. The material or primitive does not split patches.
//  - Slivers (area < 0.5 patchSize^2) merge, smallest first, into the neighbouring patch of
//    the same surface (sharing a position) with the closest normal: within 35 degrees, failing
//    that 60, failing that 85; never into a patch facing away. Clutter - slivers of separate
//    objects smaller than a sliver (leaves, chain links) - in one grid cell and within 60
//    degrees of each other share one patch. Area-light patches only merge among themselves.
//  - Triangle normals follow the winding, turned to the side the vertex normals face.
//  - albedo: area-weighted baseColorFactor x texture averaged over each triangle (stratified
//    samples, bilinear, repeat wrapping, sRGB decoded; a box-filtered mip level when the
//    triangle covers many texels); for Mask and Blend materials texels count by alpha, as in
//    Material::meanAlbedo. emission: area-weighted pi * Material::emissive, 0 on area lights.
//  - Patches sorted by patchOrderKey(): by facing (one of 6 axis directions), then in Morton
//    order of their centres (ties keep the grouping order). Facing first keeps the blocks of
//    the compressed transport matrix on one surface orientation, where its colour is uniform
//    (measured on the Cornell Box: mean error of the compressed indirect light 3.3 -> 2.2 %).
//  - samples: stratified over the patch's area, uniform in the chosen triangle; normal is the
//    interpolated vertex normal turned to the patch normal's side.
//  - vertexWeights: from the vertex's own patches, a search through neighbouring patches
//    (sharing a position) that face within 60 degrees of the vertex normal and have their
//    centre within 1.5 patchSize; weight area * (1 - d / (1.5 patchSize))^2 (the own patches
//    at least area / 100), the 4 largest, normalised; without any, the own patch that faces
//    the vertex normal best. Light never blends across surfaces that share no vertex position,
//    across a crease sharper than 60 degrees, or between area lights and other surfaces.
// Orders and ties use areas quantised relative to patchSize^2, so the same scene scaled (with
// its patch size) makes the same decisions - unless a value lies within rounding of a
// threshold or cell boundary (the tests check scales 1e-3 and 1e3). Deterministic. Throws
// bounce::Error for invalid input, a patch size that is not finite and > 0, samplesPerPatch
// outside 1..64 or a scene without area. Patch::area is > 0 for every patch (zero-area
// triangles join a neighbour).
PatchSet buildPatches(const scene::Scene& renderScene, float patchSize, const PatchOptions& options,
                      const Progress& progress = {});

// The order buildPatches() sorts patches in: the Morton (Z-order) code of the centre quantised
// to 21 bits per axis over `bounds`, the bounds of the render scene's vertices
// (meshBounds(renderScene)): q = min(floor(2^21 (c - min) / (max - min)), 2^21 - 1) in double
// precision, 0 on a flat axis; x in bit 0, y in bit 1, z in bit 2 of each triple. Points
// outside the bounds are clamped to them.
uint64_t patchMortonCode(const glm::vec3& centre, const scene::Bounds& bounds);
// The facing of a normal: 2 * dominant axis + (component > 0), in 0..5.
uint32_t patchFacing(const glm::vec3& normal);
// The sort key: facing in bits 61..63, then the Morton code without its 2 lowest bits.
uint64_t patchOrderKey(const Patch& patch, const scene::Bounds& bounds);
scene::Bounds meshBounds(const scene::Scene& scene);  // of all vertices


}  // namespace bounce::bake
