// PNG through stb_image / stb_image_write (Debian's libstb ships the implementations).
#include <stb_image.h>
#include <stb_image_write.h>

#include "engine/error.h"
#include "engine/image/image_checks.h"
#include "engine/image/image_io.h"

#include <cstring>
#include <string>

namespace bounce::image {

namespace {

std::string stbReason() {
  const char* reason = stbi_failure_reason();
  return reason ? reason : "unknown stb_image error";
}

}  // namespace

void writePng(const std::filesystem::path& path, const ImageRGBA8& image) {
  detail::checkWritable("PNG", path, image.width, image.height, image.pixels.size());
  if (!stbi_write_png(path.string().c_str(), int(image.width), int(image.height), 4,
                      image.pixels.data(), int(image.width * 4)))
    detail::fail("cannot write PNG", path, "stb_image_write failed (directory missing or not writable?)");
}

ImageRGBA8 readPng(const std::filesystem::path& path) {
  const std::string name = path.string();
  int w = 0, h = 0, channels = 0;
  // Read the header first so a corrupt size is rejected before any allocation.
  if (!stbi_info(name.c_str(), &w, &h, &channels))
    detail::fail("cannot read PNG", path, stbReason());
  detail::checkHeaderSize("PNG", path, w, h);
  stbi_uc* data = stbi_load(name.c_str(), &w, &h, &channels, 4);
  if (!data) detail::fail("cannot read PNG", path, stbReason());
  ImageRGBA8 image{uint32_t(w), uint32_t(h)};
  std::memcpy(image.pixels.data(), data, image.pixels.size());
  stbi_image_free(data);
  return image;
}

}  // namespace bounce::image
