#include "engine/scene/gltf_images.h"

#include <stb_image.h>

#include <array>
#include <cmath>

namespace bounce::scene::detail {

bool keepEncodedImage(tinygltf::Image* image, const int imageIndex, std::string*, std::string*,
                      int, int, const unsigned char* bytes, int size, void* userPointer) {
  // For bufferView images tinygltf computes `bytes` from an unchecked offset: never read it.
  if (image->bufferView >= 0 || imageIndex < 0 || size <= 0) return true;
  auto* images = static_cast<EncodedImages*>(userPointer);
  if (images->byImage.size() <= size_t(imageIndex)) images->byImage.resize(size_t(imageIndex) + 1);
  images->byImage[size_t(imageIndex)].assign(bytes, bytes + size);
  return true;
}

bool decodeImage(const uint8_t* bytes, size_t size, Texture* out, std::string* why) {
  if (size == 0 || size > size_t(INT32_MAX)) {
    *why = "no image data";
    return false;
  }
  int w = 0, h = 0, channels = 0;
  // A few bytes of header can claim a huge image; refuse before allocating for it.
  constexpr uint64_t kMaxTexels = uint64_t(1) << 28;  // 16k x 16k
  if (stbi_info_from_memory(bytes, int(size), &w, &h, &channels) && uint64_t(w) * uint64_t(h) > kMaxTexels) {
    *why = std::to_string(w) + " x " + std::to_string(h) + " is larger than bounce accepts (2^28 texels)";
    return false;
  }
  stbi_uc* pixels = stbi_load_from_memory(bytes, int(size), &w, &h, &channels, 4);
  if (!pixels) {
    const char* reason = stbi_failure_reason();
    *why = std::string("cannot decode image (") + (reason ? reason : "unknown format") + ")";
    return false;
  }
  out->width = uint32_t(w);
  out->height = uint32_t(h);
  out->rgba8.assign(pixels, pixels + size_t(w) * size_t(h) * 4);
  stbi_image_free(pixels);
  return true;
}

static const std::array<float, 256>& srgbToLinearTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) {  // IEC 61966-2-1 sRGB transfer function
      double c = i / 255.0;
      t[size_t(i)] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return t;
  }();
  return table;
}

glm::vec3 meanLinearColour(const Texture& texture, bool alphaWeighted) {
  const auto& lut = srgbToLinearTable();
  double sum[3] = {0, 0, 0}, weight = 0;
  const uint8_t* p = texture.rgba8.data();
  size_t texels = size_t(texture.width) * texture.height;
  for (size_t i = 0; i < texels; ++i, p += 4) {
    double w = alphaWeighted ? p[3] / 255.0 : 1.0;
    sum[0] += w * lut[p[0]];
    sum[1] += w * lut[p[1]];
    sum[2] += w * lut[p[2]];
    weight += w;
  }
  if (weight <= 0) return glm::vec3(0);
  return glm::vec3(float(sum[0] / weight), float(sum[1] / weight), float(sum[2] / weight));
}

}  // namespace bounce::scene::detail
