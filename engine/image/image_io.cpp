#include "engine/image/image_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "engine/error.h"
#include "engine/image/image_checks.h"

namespace bounce::image {

namespace detail {

void fail(const char* what, const std::filesystem::path& path, const std::string& problem) {
  throw Error(std::string(what) + " '" + path.string() + "': " + problem);
}

void checkWritable(const char* what, const std::filesystem::path& path, uint32_t width,
                   uint32_t height, size_t valueCount) {
  if (width == 0 || height == 0 || width > kMaxImageDimension || height > kMaxImageDimension)
    fail(what, path, "image size " + std::to_string(width) + "x" + std::to_string(height) +
                         " is empty or larger than " + std::to_string(kMaxImageDimension));
  size_t expected = size_t(width) * height * 4;
  if (valueCount != expected)
    fail(what, path, "image has " + std::to_string(valueCount) + " values, " +
                         std::to_string(width) + "x" + std::to_string(height) + " RGBA needs " +
                         std::to_string(expected));
}

void checkHeaderSize(const char* what, const std::filesystem::path& path, int64_t width,
                     int64_t height) {
  if (width <= 0 || height <= 0 || width > kMaxImageDimension || height > kMaxImageDimension)
    fail(what, path, "header size " + std::to_string(width) + "x" + std::to_string(height) +
                         " is empty or larger than " + std::to_string(kMaxImageDimension) +
                         " (corrupt file?)");
}

}  // namespace detail

ImageRGBA8 quantizeToRgba8(const ImageRGBA32F& encoded) {
  ImageRGBA8 out(encoded.width, encoded.height);
  for (size_t i = 0; i < out.pixels.size(); ++i) {
    float v = encoded.pixels[i];
    v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
    out.pixels[i] = uint8_t(std::lround(v * 255.0f));
  }
  return out;
}

namespace {

enum class HdrFormat { Exr, Pfm };

HdrFormat hdrFormatOf(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".exr") return HdrFormat::Exr;
  if (ext == ".pfm") return HdrFormat::Pfm;
  detail::fail("HDR image", path, "unknown extension '" + ext + "' (use .exr or .pfm)");
}

}  // namespace

void writeHdr(const std::filesystem::path& path, const ImageRGBA32F& image) {
  if (hdrFormatOf(path) == HdrFormat::Exr)
    writeExr(path, image);
  else
    writePfm(path, image);
}

ImageRGBA32F readHdr(const std::filesystem::path& path) {
  return hdrFormatOf(path) == HdrFormat::Exr ? readExr(path) : readPfm(path);
}

}  // namespace bounce::image
