#pragma once
// Image files: PNG (8-bit display-encoded, stb), OpenEXR and PFM (floating-point
// scene-linear). All functions throw bounce::Error naming the path on failure: unwritable
// location, missing, corrupt or truncated file, pixel count not matching the size, or a size
// over kMaxImageDimension.
#include <filesystem>

#include "engine/image/image.h"

namespace bounce::image {

enum class ExrPixelType { Float, Half };

// OpenEXR, RGBA, ZIP-compressed (lossless). Float is bit-exact; Half rounds each value to
// the nearest half (relative error <= 2^-11, values beyond 65504 become infinity).
void writeExr(const std::filesystem::path& path, const ImageRGBA32F& image,
              ExrPixelType type = ExrPixelType::Float);
// Reads half or float channels R, G, B, A; a missing A reads as 1. A file without any of
// R, G, B is rejected (luminance-only or layered files are not scene colour here).
ImageRGBA32F readExr(const std::filesystem::path& path);

// Portable float map ("PF", three channels, little-endian, bottom row first as the format
// specifies). Alpha is not stored: readPfm returns alpha 1. Also reads greyscale "Pf" and
// big-endian files.
void writePfm(const std::filesystem::path& path, const ImageRGBA32F& image);
ImageRGBA32F readPfm(const std::filesystem::path& path);

// PNG, 8-bit RGBA. readPng converts any PNG (grey, 16-bit, palette) to 8-bit RGBA.
void writePng(const std::filesystem::path& path, const ImageRGBA8& image);
ImageRGBA8 readPng(const std::filesystem::path& path);

// Floating-point output by extension (case-insensitive): ".exr" (float) or ".pfm".
void writeHdr(const std::filesystem::path& path, const ImageRGBA32F& image);
ImageRGBA32F readHdr(const std::filesystem::path& path);

}  // namespace bounce::image
