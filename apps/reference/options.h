#pragma once
// Command line of the reference app.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace bounce::reference {

struct Options {
  std::filesystem::path scene;            // empty: the built-in Cornell Box ("cornell-box")
  std::optional<uint32_t> width, height;  // default: 512x512 for a square camera, else 1280x720
  uint32_t spp = 256;
  uint32_t bounces = 32;                  // after the first hit; 0: direct light only
  uint64_t seed = 1;
  uint32_t firstSample = 0;
  uint32_t jobs = 0;                      // 0: all cores
  bool jitter = false;                    // jitter camera rays over the pixel (antialiasing)
  std::filesystem::path cameraPath;
  std::optional<uint64_t> frame;          // default: the last frame (what walkthrough writes)
  uint64_t frames = 8;                    // walkthrough's headless default
  std::filesystem::path outDir = "out";
  std::string view = "Standard";
  float exposure = 0.0f;
  bool quiet = false;                     // no progress bar
  bool help = false;
};

// Throws bounce::Error naming the argument on anything unknown, missing or absurd.
Options parseOptions(const std::vector<std::string>& args);
std::string usage();

}  // namespace bounce::reference
