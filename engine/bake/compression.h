#pragma once
// Block compression of a transport matrix into the format of block_format.h (its words:
// shaders/shared.h; docs/bake-format.md). Patches are already in Morton order of their centres -
// buildPatches() sorts them - so nearby patches share blocks.
// The row and column colour factors carry the part of the matrix's colour that follows its
// receiver or its sender (e.g. a receiver next to the red wall sees red light from every
// sender), factored out before the blocks are fitted.
// Codes encode the channel mean of an entry (square-root companding: fine steps for small
// values); the per-block map per channel (t^2 and t terms: both vanish at q = 0, so a zero
// entry - two patches that do not see each other - stays exactly zero) carries the block's
// colour.
// The chroma bytes carry the colour that follows the receiver inside one block column: light
// that reached a receiver through two or more bounces takes the colour of the surfaces it
// bounced off, which differs between neighbouring receivers and between the regions they see,
// so neither the row and column factors nor a block's map can hold it (measured, Sponza 5k
// patches, infinite bounces, the first bounce outside: per patch under the sun 1.37 % -> 0.7 %
// error for 6 % more bytes).
// compressMatrix() chooses: globalScale = largest entry / 1024 (scales stay far from the half
// range's ends; no subnormal scales are written); codes from the mean, then twice the
// least-squares map for the codes (rows weighted by 1 / their row sum^2, i.e. for error
// relative to each receiver) and the best code for that map.
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/block_format.h"
#include "engine/bake/sparse.h"
#include "engine/bake/transport.h"

namespace bounce::bake {

enum class Compression { None, Block8, Block16 };

std::string compressionName(Compression c);          // "none", "block8", "block16"
Compression parseCompression(const std::string& s);  // throws bounce::Error naming s

// The first bounce (F itself, the light that comes straight from the senders) can stay out
// of the compressed matrix: the blocks then encode T - F (two bounces and more: smooth,
// coloured, of a smaller dynamic range) and the gather adds F B0 exactly from F's non-zeros.
// In an occluded sunlit scene a shaded patch's light comes through a few direct entries
// that a block's codes resolve poorly (measured, Sponza 5k patches, infinite bounces: per
// patch under the sun 3.6 % -> 1.4 % error, random B0 0.11 % -> 0.03 %; 4 MB of F's
// entries beside 24 MB of blocks). Auto separates it when F's entries (8 bytes each) weigh at
// most kFirstBounceShare of the matrix's non-zero blocks and K > 1 (K = 1: T is F).
enum class FirstBounce { Auto, Separate, InMatrix };
std::string firstBounceName(FirstBounce f);          // "auto", "separate", "in-matrix"
FirstBounce parseFirstBounce(const std::string& s);  // throws bounce::Error naming s
constexpr double kFirstBounceShare = 0.25;

// Exact row sums: after its blocks are encoded, each row's colour factor is rescaled so that
// its decoded sum is its exact sum, per channel. A uniform input (a furnace) is then exact
// whatever the quantisation, and the per-row bias of the codes is gone (measured, infinite
// bounces, block16: Cornell 4.2k patches, random B0, mean error 0.66 % -> 0.05 %, the scene's
// light 0.94 % -> 0.49 %; Sponza 5k patches 0.37 % -> 0.11 % and 3.7 % -> 3.6 %).
//
// Block dropping (opt-in, dropBudget > 0): a block whose entries carry a negligible share of
// its rows' light is not stored. Most blocks of a multi-bounce matrix of an occluded scene are
// such (light that reached a distant room through two or three bounces): at 9.4k Sponza
// patches 46 % of the infinite-bounce matrix's blocks can go while no row loses more than
// 0.1 % of its light for a uniform input. Per block row, blocks are dropped in increasing order of their largest
// row share while every row's dropped blocks carry at most dropBudget of its sum; the exact
// row sums then give their light to the row's kept entries in proportion, so a uniform input
// stays exact, and for any input a row's error from dropping is at most dropBudget x its sum
// x the largest input. Not the default: under sunlight a patch in shade may get most of its
// little light through such blocks (Sponza, 5k patches, budget 0.001: 32 % fewer blocks and
// the light-weighted error 0.69 -> 0.73 %, but 849 patches more than 10 % off).
constexpr double kMaxDropBudget = 0.05;
constexpr double kDefaultDropBudget = 0.0;
// The budget is stored as a float (BakeParams::dropBudget), so the top end is float(0.05), a
// little above 0.05: a budget given as "0.05" is in range. False for NaN.
inline bool validDropBudget(double budget) { return budget >= 0 && budget <= double(float(kMaxDropBudget)); }
// Throws bounce::Error, prefixed with `what`, unless validDropBudget(budget).
void checkDropBudget(double budget, const char* what);

// Multi-threaded (jobs threads, 0: all cores). Throws bounce::Error for blockSize not 8 or 16
// or a drop budget out of range.
// scaleFloor: the largest entry the global scale is set from is at least this (see
// compressWithoutFirstBounce).
CompressedMatrix compressMatrix(const DenseRGB& m, uint32_t blockSize, unsigned jobs = 0, double dropBudget = 0,
                                float scaleFloor = 0);
// The K-bounce matrix T compressed without its first bounce: T becomes T - F (in place, no
// copy of a matrix that can weigh a GB) and is compressed with its global scale floored at T's
// largest entry, so that blocks negligible beside T's entries stay unstored as they would in T
// itself (Sponza 5k: 89.1 % of the blocks instead of 91.6 %; T: 89.2 %); firstBounceSeparate is set.
CompressedMatrix compressWithoutFirstBounce(DenseRGB& T, const SparseMatrix& F, uint32_t blockSize, unsigned jobs = 0,
                                            double dropBudget = 0);
DenseRGB decompressMatrix(const CompressedMatrix& m);
// y = M x in double precision (the CPU reference of the GPU gather over this format): the
// stored blocks alone, T - F where firstBounceSeparate.
std::vector<glm::dvec3> multiply(const CompressedMatrix& m, const std::vector<glm::vec3>& x);
// T x: multiply() plus, where firstBounceSeparate, F x from F's non-zeros (the gather's
// result). Throws bounce::Error if F does not fit.
std::vector<glm::dvec3> multiplyTransport(const CompressedMatrix& m, const SparseMatrix& F,
                                          const std::vector<glm::vec3>& x);
// The GPU bytes of F's non-zeros beside a matrix that leaves the first bounce out (8 per
// entry and 4 per row start; 0 where it keeps it): part of what the matrix costs.
inline uint64_t firstBounceBytes(const CompressedMatrix& m, const SparseMatrix& F) {
  return m.firstBounceSeparate ? 8 * F.nonZeros() + 4 * uint64_t(F.rowStart.size()) : 0;
}
// What the matrix costs in all: its blocks and tables, and F's entries where it needs them.
inline uint64_t storedBytes(const CompressedMatrix& m, const SparseMatrix& F) {
  return m.bytes() + firstBounceBytes(m, F);
}
// Whether `mode` separates the first bounce of the K-bounce matrix T from F (Auto: see
// FirstBounce; the block count is that of T's non-zero blocks of size blockSize).
bool separatesFirstBounce(FirstBounce mode, int bounces, const SparseMatrix& F, const DenseRGB& T, uint32_t blockSize);
// T - F in place (entries clamped at 0: rounding). Throws bounce::Error if F does not fit T.
void subtractFirstBounce(DenseRGB& T, const SparseMatrix& F);

struct CompressionError {
  double mean = 0, max = 0;  // relative error of M x per patch (see below)
  double energy = 0;         // sum_i |y'_i - y_i|_1 / sum_i |y_i|_1: the error weighted by the light
  double meanLit = 0;        // mean of e_i over the patches with |y_i|_1 >= 1 % of the mean
  double litShare = 0;       // the share of patches (and inputs) meanLit counts
  uint64_t samples = 0;      // patches x inputs measured
  double difference = 0, light = 0;  // sum_i |y'_i - y_i|_1 and sum_i |y_i|_1 (energy's terms)
};
// For each x in `inputs`: per patch e_i = |y'_i - y_i|_1 / max(|y_i|_1, 1e-3 * mean_i |y_i|_1),
// y = exact x, y' = compressed x; mean and max over patches and inputs. (In a sunlit scene
// many patches get almost nothing - Sponza: 44 % of the patches under 1 % of the mean - and
// their relative errors dominate `mean`; meanLit leaves them out.)
// F: the form factors, needed where compressed.firstBounceSeparate (null otherwise); exact is T.
CompressionError measureCompressionError(const CompressedMatrix& compressed, const DenseRGB& exact,
                                         const std::vector<std::vector<glm::vec3>>& inputs,
                                         const SparseMatrix* F = nullptr);
// The same measure of one approximate result against an exact one (one input); throws
// bounce::Error for vectors of different sizes. Also what the bench uses to compare the
// light of two form-factor ray counts (their Monte Carlo noise).
CompressionError compareLight(const std::vector<glm::dvec3>& approx, const std::vector<glm::dvec3>& exact);
// The measure over all the parts' patches and inputs together, as if measured at once.
CompressionError mergeCompressionErrors(const std::vector<CompressionError>& parts);

}  // namespace bounce::bake
