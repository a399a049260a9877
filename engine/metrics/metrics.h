#pragma once
// Image metrics for comparing a rendered image ("test") against a reference: SSIM, PSNR,
// relative MSE and a false-colour relative-error image. The second image argument is always
// the reference; SSIM and PSNR are symmetric, relative MSE and the error image are not.
//
// Inputs are checked: both images non-empty, the same size, pixel arrays of width*height*4
// values, and (for SSIM) at least 11x11; float images must have finite R, G, B (alpha is
// ignored by every metric here and never checked). Any violation throws bounce::Error naming
// the metric, the sizes or the first bad pixel (row-major order, test image first).
//
// SSIM (Wang, Bovik, Sheikh, Simoncelli, "Image quality assessment: from error visibility to
// structural similarity", IEEE TIP 13(4), 2004):
//   SSIM(x, y) = (2 mu_x mu_y + C1)(2 sigma_xy + C2) / ((mu_x^2 + mu_y^2 + C1)(sigma_x^2 +
//   sigma_y^2 + C2)),  C1 = (K1 L)^2, C2 = (K2 L)^2, K1 = 0.01, K2 = 0.03,
// with the local means, variances and covariance weighted by an 11x11 circular-symmetric
// Gaussian window of standard deviation 1.5 pixels, normalised to sum 1, and L the dynamic
// range of the values. Like the authors' reference MATLAB code (ssim_index.m, filter2 with
// 'valid'), the window is only placed where it lies wholly inside the image: no padding, so
// no invented border values, and the SSIM map is (width - 10) x (height - 10). Also like it
// (and unlike the later ssim.m), images are compared at their native resolution with no
// automatic downsampling, and variances use the Gaussian weights directly (no N/(N-1)
// sample correction). The mean SSIM is the plain mean of the map. The Gaussian is separable,
// so it is applied as two 11-tap passes in double precision, in cache-sized tiles on up to 8
// threads: a 3840x2160 pair costs about 0.12 s of CPU per channel (display RGB: 0.36 s of
// CPU, about 0.2 s on 2 idle cores), and agrees with a direct 2-D sum to ~1e-13.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/image/image.h"

namespace bounce::metrics {

inline constexpr int kSsimWindowSize = 11;     // taps per axis
inline constexpr int kSsimWindowRadius = 5;    // (kSsimWindowSize - 1) / 2
inline constexpr double kSsimSigma = 1.5;      // pixels
inline constexpr double kSsimK1 = 0.01;
inline constexpr double kSsimK2 = 0.03;

// The normalised 1-D Gaussian of the SSIM window: w[i] ~ exp(-(i-5)^2 / (2 sigma^2)),
// sum 1. The 2-D window is the outer product w[i] w[j] (also sum 1).
std::array<double, kSsimWindowSize> ssimGaussianTaps();

struct SsimResult {
  double mean = 0.0;          // mean of the SSIM map: 1 for identical images
  double dynamicRange = 0.0;  // the L used for C1 and C2
  // Per-window SSIM, row-major, only when asked for: mapWidth = width - 10, mapHeight =
  // height - 10; map[y * mapWidth + x] is the window centred on image pixel (x + 5, y + 5).
  // For the display RGB variant each entry is the mean of the three channels' values.
  uint32_t mapWidth = 0, mapHeight = 0;
  std::vector<float> map;
};

// SSIM of one channel: two planes of width*height values (row-major) with dynamic range L.
// The building block of the image variants below; also for callers with their own planes.
// Throws bounce::Error for a size below 11x11, L <= 0 or non-finite, or a non-finite value.
SsimResult ssimPlane(std::span<const float> test, std::span<const float> reference, uint32_t width,
                     uint32_t height, double dynamicRange, bool keepMap = false);

// SSIM of display (8-bit, display-encoded) images, values / 255, L = 1: SSIM computed on R,
// G and B separately and averaged (mean = mean of the three channel means), so an error in
// any channel counts, including colour shifts that keep luma. Alpha is ignored.
SsimResult ssimDisplay(const image::ImageRGBA8& test, const image::ImageRGBA8& reference,
                       bool keepMap = false);

// SSIM of display images on their luma Y' = 0.2126 R' + 0.7152 G' + 0.0722 B' (Rec.709
// weights applied to the encoded values / 255), L = 1: the single-channel variant most
// published numbers use for colour images.
SsimResult ssimDisplayLuma(const image::ImageRGBA8& test, const image::ImageRGBA8& reference,
                           bool keepMap = false);

// Rec.709 / sRGB relative luminance of scene-linear RGB.
inline double linearLuminance(double r, double g, double b) {
  return 0.2126 * r + 0.7152 * g + 0.0722 * b;
}

// The dynamic range L that ssimLinearLuminance uses by default for a reference image: the
// 99.9th percentile (nearest rank) of its luminance. Linear renders have no fixed white;
// the maximum is set by a few fireflies or the light source's own pixels, which would make
// C1 and C2 so large that SSIM stops seeing errors in the rest of the image, while the
// 99.9th percentile ignores up to 0.1% of outliers and still tracks the brightest real
// content. Falls back to the maximum when the percentile is <= 0, and to 1 for a reference
// with no positive luminance at all (a black image). Throws for an empty or non-finite image.
double linearLuminanceDynamicRange(const image::ImageRGBA32F& reference);

// SSIM of the linear luminance Y = 0.2126 R + 0.7152 G + 0.0722 B of scene-linear images.
// dynamicRange <= 0 (default) means linearLuminanceDynamicRange(reference); pass the same
// explicit L to compare several test images against one reference on one scale (the auto
// choice already does that, as it depends on the reference only).
SsimResult ssimLinearLuminance(const image::ImageRGBA32F& test, const image::ImageRGBA32F& reference,
                               double dynamicRange = 0.0, bool keepMap = false);

// Mean squared error of display images over all pixels and the R, G, B channels, in 8-bit
// units (values 0..255).
double mseDisplay(const image::ImageRGBA8& test, const image::ImageRGBA8& reference);

// PSNR in dB of display images: 10 log10(255^2 / MSE) with the MSE of mseDisplay. Identical
// images give +infinity (returned as such; see psnrForJson for records).
double psnrDisplay(const image::ImageRGBA8& test, const image::ImageRGBA8& reference);

// How PSNR is written to JSON/CSV records: values above kPsnrJsonCapDb (including +infinity
// for identical images) are written as kPsnrJsonCapDb, so the field is always a number that
// plots and sorts. 100 dB is an RMS error of 0.0026 of one 8-bit step: invisible; any two
// images at or above the cap are equal for every practical purpose.
inline constexpr double kPsnrJsonCapDb = 100.0;
inline double psnrForJson(double psnrDb) { return psnrDb > kPsnrJsonCapDb ? kPsnrJsonCapDb : psnrDb; }

// Relative MSE of scene-linear images, the usual definition in rendering papers (e.g. the
// denoising and path-guiding literature): mean over pixels and the R, G, B channels of
// (a - b)^2 / (b^2 + eps), b = reference. eps = 1e-2 keeps near-black reference pixels from
// dominating (an error of 0.1 on a black pixel counts as 1, like a 100% error on a bright
// one) while bright pixels are measured relative to their value.
inline constexpr double kRelMseEpsilon = 1e-2;
double relativeMse(const image::ImageRGBA32F& test, const image::ImageRGBA32F& reference,
                   double epsilon = kRelMseEpsilon);

// The false-colour map: a 9-stop approximation of matplotlib's "inferno" (perceptually
// ordered: lightness rises monotonically from near black to pale yellow, and it survives
// printing in grey), interpolated linearly between stops in encoded RGB.
// colourMap(0) is the zero colour, colourMap(t >= 1) the brightest; t is clamped to [0, 1]
// and NaN maps to the zero colour.
std::array<uint8_t, 3> colourMap(double t);
inline constexpr std::array<uint8_t, 3> kColourMapZero = {0, 0, 4};

// Any non-negative per-pixel quantity (width*height values, row-major) as a false-colour
// image: colourMap(value / maxValue), alpha 255. E.g. 1 - SSIM map. maxValue must be > 0.
image::ImageRGBA8 falseColourImage(std::span<const float> values, uint32_t width, uint32_t height,
                                   double maxValue);

// Per-pixel relative error of linear luminance, |Y_a - Y_b| / (|Y_b| + eps) with b the
// reference, as a false-colour image: 0 -> kColourMapZero (dark), >= maxError -> brightest.
// eps = 1e-2 as for relativeMse. Throws for maxError <= 0 or non-finite.
image::ImageRGBA8 relativeErrorImage(const image::ImageRGBA32F& test, const image::ImageRGBA32F& reference,
                                     double maxError, double epsilon = kRelMseEpsilon);

// A horizontal legend for the false-colour images: colourMap(x / (width - 1)) in every row,
// so the left edge is 0 and the right edge is the maxError/maxValue used. Throws for a zero
// or oversized width or height.
image::ImageRGBA8 colourBarLegend(uint32_t width, uint32_t height);

}  // namespace bounce::metrics
