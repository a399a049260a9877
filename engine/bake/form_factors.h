#pragma once
// Form factors by ray casting with Embree 3: from stratified points on each patch, cosine-
// weighted hemisphere directions (stratified); a ray that hits patch j's front side (either
// side for double-sided materials) adds 1/R to F_ij. Rows are sparse. The estimator has no
// 1/r^2 term, so touching and adjacent patches are no singularity. Ray origins are offset
// relative to the patch size (scale invariant). Multi-threaded (TBB), deterministic for a seed
// whatever the thread count.
//
// Details:
//  - Ray r of patch i uses point r of a shuffled, Owen-scrambled 4D Sobol sequence seeded by
//    (seed, i): two coordinates pick the direction (concentric map, cosine-weighted about the
//    triangle's geometric normal turned to the side of Patch::normal), two the position (a
//    triangle by area, then a uniform point in it). Jointly stratified: for the faces of a cube
//    the standard deviation of F is 0.3-0.6 of plain Monte Carlo's at 1024-4096 rays.
//  - The side of a hit is that of the hit triangle (counter-clockwise = front) and the material
//    of its primitive: the back of a single-sided surface absorbs the ray (as shadow maps block
//    light from both sides); MASK materials are holes where baseColorFactor.a times the nearest
//    texel's alpha (repeat wrapping) is below alphaCutoff. Misses count nowhere. A hit on the
//    patch itself is stored (only non-flat patches can have one).
//  - Origins are lifted off the surface by max(1e-4 patchSize, 2^-18 |coordinates|), tnear 0,
//    so a closed watertight mesh loses no ray (its row sums are exactly 1).
//  - The BVH is built on one thread so that it, and therefore F, is the same for any jobs.
//  - Validation: raysPerPatch in 16..2^20, jobs <= 4096, a finite patchSize > 0, at least one
//    patch, every render triangle in exactly the patch that lists it (trianglePatch), each patch
//    with triangles and area > 0, indices and primitives within the scene.
#include <cstdint>

#include "engine/bake/patches.h"
#include "engine/bake/progress.h"
#include "engine/bake/sparse.h"

namespace bounce::bake {

struct FormFactorOptions {
  uint32_t raysPerPatch = 1024;  // 16 .. 1<<20
  uint32_t seed = 1;
  unsigned jobs = 0;  // threads; 0: all cores
};

struct FormFactorStats {
  double rowSumMin = 0, rowSumMax = 0, rowSumMean = 0;
  // sum_ij |A_i F_ij - A_j F_ji| / sum_ij (A_i F_ij + A_j F_ji), over all pairs
  double reciprocityError = 0;
  uint64_t rays = 0;
  double seconds = 0;
};

// F for the patches of renderScene (the mesh buildPatches() was given). Throws bounce::Error
// for bad options, bake::Cancelled when cancelled.
SparseMatrix computeFormFactors(const scene::Scene& renderScene, const PatchSet& patches,
                                const FormFactorOptions& options, const Progress& progress = {},
                                FormFactorStats* stats = nullptr);

// The same rays as computeFormFactors() (so the same options give F's rays), each hit counted
// at the sender's sample nearest to the hit point: rows are patches, column j * S + s is
// sample s of patch j (S = patches.samplesPerPatch), and summing a row's columns of patch j
// gives F_ij exactly. The first bounce gathered over these columns and the samples' own
// radiosity sees where on a sender the light falls (sun and shadow inside one patch), which
// the patch's mean radiosity loses (measured, Sponza 5k patches, the first bounce of the
// patches on screen against the path tracer's: patch means 0.79-0.86, 8 samples 0.91).
SparseMatrix computeSenderSampleFormFactors(const scene::Scene& renderScene, const PatchSet& patches,
                                            const FormFactorOptions& options, const Progress& progress = {});

// Vertex gather (the final gather of radiosity): per render vertex, cosine-weighted rays about
// its normal (a degenerate normal: its first patch's) from the vertex lifted like a patch's
// ray origins, with the form factors' hit rules; G_vj = the fraction of v's rays that reach
// patch j. Forward shading then gets E_v = sum_j G_vj B_j with the patches' radiosity
// B = B0 + rho H instead of a blend of the nearby patches' H: contact shadows, the inside of
// folds and the dark side of thin walls at the render mesh's resolution, not the patches'.
// Rays are a Sobol sequence per (seed, vertex), so G does not depend on jobs.
// On the GPU an entry is one word: the patch in 22 bits, the ray count in 10.
constexpr uint32_t kMinVertexGatherRays = 16, kMaxVertexGatherRays = 1023;
constexpr uint32_t kVertexGatherPatchBits = 22;

struct VertexGatherOptions {
  uint32_t rays = 0;  // per vertex; 0: no vertex gather (the patches' H is blended)
  uint32_t seed = 1;
  unsigned jobs = 0;
};

// G (render vertices x patches). Throws bounce::Error for rays outside
// kMinVertexGatherRays..kMaxVertexGatherRays or an inconsistent patch set, bake::Cancelled.
SparseMatrix computeVertexGather(const scene::Scene& renderScene, const PatchSet& patches,
                                 const VertexGatherOptions& options, const Progress& progress = {});

// The statistics of an F (row sums, reciprocity) without rays/seconds.
FormFactorStats formFactorStats(const SparseMatrix& F, const PatchSet& patches);

namespace detail {
// The unit-square coordinates of ray `ray` of patch `patch` for a seed, before they are warped:
// (direction u, v, position u, v), a shuffled Owen-scrambled 4D Sobol point. Exposed for tests
// of the stratification.
glm::vec4 rayCoordinates(uint32_t seed, uint32_t patch, uint32_t ray);
}  // namespace detail

}  // namespace bounce::bake
