#pragma once
// Accuracy of one engine frame against the reference, as the sweep records it. The engine's
// indirect-only image is its full frame minus its direct-only frame (the same camera with
// indirect light off), the reference's is the path tracer's own split. Display images of
// both come from the same CPU display transform (colour::DisplayTransform at EV 0), so the
// comparison sees GI differences, not two implementations of the transform.
#include <nlohmann/json.hpp>

#include "engine/colour/display_transform.h"
#include "engine/image/image.h"

namespace bounce::bench {

struct FrameSet {
  image::ImageRGBA32F full, direct, indirect;  // scene-linear
};

// full - direct, clamped at 0 (half-float rounding of the two frames).
image::ImageRGBA32F indirectOf(const image::ImageRGBA32F& full, const image::ImageRGBA32F& direct);

image::ImageRGBA8 displayImage(const image::ImageRGBA32F& linear, const colour::DisplayTransform& display);

// The record fields (docs/bench-records.md, plus the variants docs/measurements.md names):
//   ssim, psnr                       display image (SSIM: mean of R, G, B)
//   ssim_linear                      linear luminance (L = 99.9th percentile of the reference)
//   rel_mse                          linear RGB
//   ssim_indirect, psnr_indirect     display image of the indirect light alone
//   ssim_indirect_linear, rel_mse_indirect
//   ssim_direct                      display SSIM of the direct-only frames (consistency)
//   indirect_energy_ratio            mean linear luminance of our indirect image over the
//                                    reference's (1: the same amount of bounced light)
nlohmann::json accuracyFields(const FrameSet& ours, const FrameSet& reference, const colour::DisplayTransform& display);

}  // namespace bounce::bench
