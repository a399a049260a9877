#pragma once
// Temporal radiosity (docs/radiosity.md, temporal radiosity): the CPU reference of
// the "gi temporal" pass (passes/radiosity/temporal_gather.h, shaders/gi_temporal*.comp), which estimates the
// compressed gather H = T B0 from Q samples per patch per frame (alias_table.h) and carries
// the estimate across frames.
//
// Estimator. est_t(T x)_i = R_i / Q * sum_s T_ij,c / w_ij * x_j,c over Q samples j ~ w_ij / R_i
// drawn from a random stream of (seed, patch, frame, sample) - a hash, so no two patches or
// frames share numbers; bit-identical for a fixed seed. Unbiased: E[est_t(T x)] = T x.
//
// No lag, no flicker. T is fixed and linear, so the history is carried through a light change
// exactly, as a control variate:
//   H_t = (1 - a) (H_{t-1} + est_t(T (B0_t - B0_{t-1}))) + a est_t(T B0_t)
//       = (1 - a) H_{t-1} + est_t(T (B0_t - (1 - a) B0_{t-1}))        (the same samples)
// E[H_t] = T B0_t whenever E[H_{t-1}] = T B0_{t-1}: the expectation never lags, whatever a.
// a only trades noise: a = 1 / (n + 1) after n frames averages them all (the error falls like
// 1/sqrt(n + 1) under static light); a large change of B0 would carry as much noise in the
// difference term as a fresh estimate, so a grows with the relative change r of B0:
//   a_t = max(1 / (n_{t-1} + 1), min(1, kChangeGain * r_t), 1 - w),   n_t = 1 / a_t
// (a = 1: a fresh estimate, e.g. after a light jumps). a depends on B0 only, never on the
// samples, so every frame stays unbiased. Under static light a reaches 1 - w after
// settleFrames() = ceil(1 / (1 - w)) frames; the renderer then stops running the pass (no
// dispatch, no change at all) until the lights change. The steady-state error is that of
// 1 / (1 - w) frames of samples; after a jump the error of frame k is that of k + 1 frames,
// so with w = 0.9 it is within 2x of the steady state from the 3rd frame after the jump on.
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/alias_table.h"
#include "engine/bake/compression.h"

namespace bounce::bake {

struct TemporalOptions {
  uint32_t samples = 32;  // Q per patch per frame, 1..256
  float blend = 0.9f;     // w in [0, 0.999]: the history keeps at least this weight
  uint32_t seed = 1;      // random streams
};
constexpr float kChangeGain = 2.0f;  // a >= kChangeGain * r for a relative change r of B0
// Throws bounce::Error naming the option outside its range.
void checkTemporalOptions(const TemporalOptions& o);
// Frames the pass must run after the lights last changed to reach a = 1 - w.
uint32_t settleFrames(const TemporalOptions& o);

struct TemporalControl {
  float blend = 1;        // a of this frame
  float accumulated = 1;  // n_t = 1 / a: frames' worth of samples in the estimate
  float change = 0;       // r_t
};
// The control law above; without history (first frame) a = 1.
TemporalControl temporalControl(float previousAccumulated, float change, float blend, bool history);
// r = sum_j lum|B0_t,j - B0_{t-1},j| / max(sum_j lum|B0_t,j|, sum_j lum|B0_{t-1},j|), 0 if both are 0.
float primaryChange(const std::vector<glm::vec3>& b0, const std::vector<glm::vec3>& previous);

// The random streams (shaders/gi_temporal.comp has the same functions).
uint32_t temporalHash(uint32_t x);
uint32_t temporalRandom(uint32_t seed, uint32_t patch, uint32_t frame, uint32_t counter);

// One estimate of (T x)_row from `samples` samples of the frame's stream, in single precision
// like the shader. xColoured: x times the column colour factors (x_j * columnColour_j), at
// least n entries.
glm::vec3 estimateRow(const CompressedMatrix& m, const RowAliasTables& t, uint32_t row,
                      const std::vector<glm::vec3>& xColoured, uint32_t samples, uint32_t seed, uint32_t frame);

// The whole estimator, frame by frame (what the GPU pass computes).
class TemporalEstimator {
 public:
  // Keeps references to m and t. Throws bounce::Error for bad options or tables that do not fit.
  TemporalEstimator(const CompressedMatrix& m, const RowAliasTables& t, const TemporalOptions& o);
  // One frame with primary radiosity b0 (n entries); returns H_t.
  const std::vector<glm::vec3>& step(const std::vector<glm::vec3>& b0);
  const std::vector<glm::vec3>& irradiance() const { return h_; }
  const TemporalControl& control() const { return control_; }
  uint32_t frame() const { return frame_; }  // frames stepped so far (the next frame's index)

 private:
  const CompressedMatrix& m_;
  const RowAliasTables& t_;
  TemporalOptions o_;
  std::vector<glm::vec3> h_, previous_, y_;
  TemporalControl control_;
  uint32_t frame_ = 0;
};

// A synthetic block matrix for tests and benchmarks of any size: n patches, blocks of
// blockSize, block row r holding the blocks of columns r - band .. r + band (clamped), random
// codes, maps and colour factors from `seed`; rows listed in zeroRows get all-zero codes (zero
// rows of T). Block row `emptyBlockRow` (if < blockRows) stores no block at all.
CompressedMatrix syntheticBlockMatrix(uint32_t n, uint32_t blockSize, uint32_t band, uint32_t seed,
                                      const std::vector<uint32_t>& zeroRows = {}, uint32_t emptyBlockRow = ~0u);

}  // namespace bounce::bake
