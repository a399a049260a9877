#include "apps/bench/accuracy.h"

#include <algorithm>

#include "engine/error.h"
#include "engine/metrics/metrics.h"

namespace bounce::bench {

image::ImageRGBA32F indirectOf(const image::ImageRGBA32F& full, const image::ImageRGBA32F& direct) {
  if (full.width != direct.width || full.height != direct.height)
    throw Error("indirect image: full and direct frames differ in size");
  image::ImageRGBA32F out = full;
  for (size_t i = 0; i < out.pixels.size(); ++i)
    out.pixels[i] = (i % 4 == 3) ? 1.0f : std::max(full.pixels[i] - direct.pixels[i], 0.0f);
  return out;
}

image::ImageRGBA8 displayImage(const image::ImageRGBA32F& linear, const colour::DisplayTransform& display) {
  image::ImageRGBA32F encoded = linear;
  display.applyCpu(encoded.pixels.data(), encoded.pixelCount(), 0.0f);
  return image::quantizeToRgba8(encoded);
}

// Mean linear luminance of an image.
double meanLuminance(const image::ImageRGBA32F& img) {
  double sum = 0;
  for (size_t i = 0; i < img.pixelCount(); ++i)
    sum += metrics::linearLuminance(img.pixels[i * 4], img.pixels[i * 4 + 1], img.pixels[i * 4 + 2]);
  return img.pixelCount() ? sum / double(img.pixelCount()) : 0.0;
}

nlohmann::json accuracyFields(const FrameSet& ours, const FrameSet& reference, const colour::DisplayTransform& display) {
  nlohmann::json j;
  const image::ImageRGBA8 full = displayImage(ours.full, display), refFull = displayImage(reference.full, display);
  const image::ImageRGBA8 ind = displayImage(ours.indirect, display),
                          refInd = displayImage(reference.indirect, display);
  j["ssim"] = metrics::ssimDisplay(full, refFull).mean;
  j["psnr"] = metrics::psnrForJson(metrics::psnrDisplay(full, refFull));
  j["ssim_linear"] = metrics::ssimLinearLuminance(ours.full, reference.full).mean;
  j["rel_mse"] = metrics::relativeMse(ours.full, reference.full);
  j["ssim_indirect"] = metrics::ssimDisplay(ind, refInd).mean;
  j["psnr_indirect"] = metrics::psnrForJson(metrics::psnrDisplay(ind, refInd));
  j["ssim_indirect_linear"] = metrics::ssimLinearLuminance(ours.indirect, reference.indirect).mean;
  j["rel_mse_indirect"] = metrics::relativeMse(ours.indirect, reference.indirect);
  const double refIndirect = meanLuminance(reference.indirect);
  if (refIndirect > 0) j["indirect_energy_ratio"] = meanLuminance(ours.indirect) / refIndirect;
  j["ssim_direct"] =
      metrics::ssimDisplay(displayImage(ours.direct, display), displayImage(reference.direct, display)).mean;
  return j;
}

}  // namespace bounce::bench
