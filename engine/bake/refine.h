#pragma once
// The render mesh: triangles longer than the patch size are refined (OpenSubdiv Far, bilinear
// scheme, uniform level per triangle so that every edge ends up at most about the patch
// size); smaller triangles are kept. Materials, primitive ranges, uv and normals are carried
// over (interpolated). Forward shading draws this mesh; buildPatches() (patches.h) groups its
// triangles into patches.
#include <cstdint>
#include <string>

#include "engine/bake/progress.h"
#include "engine/scene/scene.h"

namespace bounce::bake {

// The patch size for a target count: sqrt(total area / count) (area of non-degenerate
// triangles). Throws bounce::Error for a scene without area or an absurd count (0 or > 1e6).
// Measured: Cornell Box 1024 -> 1074 patches, 4096 -> 4204; Sponza 6000 -> about 7000 (many
// small separate parts).
float patchSizeForCount(const scene::Scene& scene, uint32_t targetCount);

// The render mesh for a patch size (see above). Per primitive, vertices with bit-identical
// position, normal and uv are welded (so shared edges are shared in OpenSubdiv's topology and
// in the output); a triangle with longest edge L > patchSize is refined to level
// ceil(log2(L / patchSize)) (at most 10, i.e. 786,432 quads - a triangle that needs more keeps
// longer edges), each quad split along its shorter diagonal, one level more where a diagonal
// still exceeds the patch size; position, normal (renormalised) and uv are interpolated.
// Area-light primitives are copied unrefined (the renderer relies on their two triangles).
// Primitive order, names, materials and flags are kept (ranges renumbered); triangles outside
// every primitive are copied to the end; materials, textures, lights, cameras, bounds, source
// and warnings are copied. Deterministic. Throws bounce::Error for invalid input (indices,
// ranges, materials, non-finite vertices), a patch size that is not finite and > 0, or a
// refined mesh over 2^31 indices (checked before refining).
scene::Scene refineScene(const scene::Scene& scene, float patchSize, const Progress& progress = {});

namespace detail {
// Shared by refineScene() and buildPatches(): throws bounce::Error naming `stage` and the scene
// when indices, primitive ranges, material indices or vertex attributes are invalid.
void validateMesh(const scene::Scene& scene, const char* stage);
std::string sceneLabel(const scene::Scene& scene);  // the source file, or "scene built in code"
}  // namespace detail

}  // namespace bounce::bake
