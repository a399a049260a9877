// Portable float map (PFM): text header "PF\n<width> <height>\n<scale>\n" followed by raw
// 32-bit floats, bottom row first; a negative scale means little-endian. The format is
// documented by Paul Debevec's HDRShop notes (https://www.pauldebevec.com/Research/HDR/PFM/).
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/image/image_checks.h"
#include "engine/image/image_io.h"

namespace bounce::image {

namespace {

uint32_t byteSwap(uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
}

// Stores or loads one float in the file's byte order.
void toFileOrder(float value, bool littleEndian, char out[4]) {
  uint32_t bits = std::bit_cast<uint32_t>(value);
  if (littleEndian != (std::endian::native == std::endian::little)) bits = byteSwap(bits);
  std::memcpy(out, &bits, 4);
}

float fromFileOrder(const char in[4], bool littleEndian) {
  uint32_t bits;
  std::memcpy(&bits, in, 4);
  if (littleEndian != (std::endian::native == std::endian::little)) bits = byteSwap(bits);
  return std::bit_cast<float>(bits);
}

}  // namespace

void writePfm(const std::filesystem::path& path, const ImageRGBA32F& image) {
  detail::checkWritable("PFM", path, image.width, image.height, image.pixels.size());
  std::ofstream file(path, std::ios::binary);
  if (!file) detail::fail("cannot write PFM", path, "cannot open for writing");
  file << "PF\n" << image.width << ' ' << image.height << "\n-1.0\n";

  std::vector<char> row(size_t(image.width) * 3 * 4);
  for (uint32_t fileRow = 0; fileRow < image.height; ++fileRow) {
    const uint32_t y = image.height - 1 - fileRow;  // PFM stores the bottom row first
    for (uint32_t x = 0; x < image.width; ++x)
      for (int c = 0; c < 3; ++c) toFileOrder(image.at(x, y)[c], true, &row[(x * 3 + c) * 4]);
    file.write(row.data(), std::streamsize(row.size()));
  }
  if (!file) detail::fail("cannot write PFM", path, "write failed (disk full?)");
}

ImageRGBA32F readPfm(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) detail::fail("cannot read PFM", path, "cannot open file");

  std::string magic;
  int64_t w = 0, h = 0;
  double scale = 0.0;
  file >> magic >> w >> h >> scale;
  if (!file || (magic != "PF" && magic != "Pf"))
    detail::fail("cannot read PFM", path, "not a PFM header (expected \"PF\" or \"Pf\", size, scale)");
  if (scale == 0.0 || !std::isfinite(scale))
    detail::fail("cannot read PFM", path, "scale must be a non-zero number");
  detail::checkHeaderSize("PFM", path, w, h);
  file.get();  // exactly one whitespace character separates the header from the data

  const int channels = magic == "PF" ? 3 : 1;
  const bool littleEndian = scale < 0.0;
  ImageRGBA32F image{uint32_t(w), uint32_t(h)};
  std::vector<char> row(size_t(w) * channels * 4);
  for (int64_t fileRow = 0; fileRow < h; ++fileRow) {
    if (!file.read(row.data(), std::streamsize(row.size())))
      detail::fail("cannot read PFM", path,
                   "truncated: row " + std::to_string(fileRow) + " of " + std::to_string(h) + " missing");
    const uint32_t y = uint32_t(h - 1 - fileRow);
    for (uint32_t x = 0; x < uint32_t(w); ++x) {
      float* px = image.at(x, y);
      for (int c = 0; c < 3; ++c)
        px[c] = fromFileOrder(&row[(size_t(x) * channels + (channels == 3 ? c : 0)) * 4], littleEndian);
      px[3] = 1.0f;
    }
  }
  return image;
}

}  // namespace bounce::image
