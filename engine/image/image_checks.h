#pragma once
// Checks shared by the image readers and writers (internal to engine/image).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace bounce::image::detail {

// Throws bounce::Error "<what> '<path>': <problem>".
[[noreturn]] void fail(const char* what, const std::filesystem::path& path,
                       const std::string& problem);

// Writers: a non-empty size within limits whose pixel array holds width*height*4 values.
void checkWritable(const char* what, const std::filesystem::path& path, uint32_t width,
                   uint32_t height, size_t valueCount);

// Readers: a size read from a file header must be positive and within kMaxImageDimension.
void checkHeaderSize(const char* what, const std::filesystem::path& path, int64_t width,
                     int64_t height);

}  // namespace bounce::image::detail
