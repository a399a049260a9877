#pragma once
// Command line of the walkthrough app.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/bake/bake.h"

namespace bounce::walkthrough {

struct Options {
  std::filesystem::path scene;       // empty: the built-in Cornell Box
  bool headless = false;
  std::optional<uint32_t> width, height;  // default: 1280x720, or square for a square camera
  std::optional<uint64_t> frames;    // default: 8 headless, unlimited in a window
  std::filesystem::path cameraPath;
  std::filesystem::path outDir = "out";
  std::string hdrFormat = "exr";     // exr | pfm
  std::filesystem::path profile;     // Chrome trace JSON
  std::filesystem::path graphDot;    // Graphviz of the last frame's compiled graph
  int device = -1;
  bool listDevices = false;
#ifdef BOUNCE_VALIDATION_BY_DEFAULT
  bool validation = true;
#else
  bool validation = false;
#endif
  float exposure = 0.0f;
  std::string view = "Standard";
  bool indirect = true;
  uint32_t shadowCubeSize = 1024, shadowMapSize = 4096;  // passes::ShadowSettings defaults
  // Radiosity GI: the method, the bake file and the shared bake flags (apps/common/bake_flags.h),
  // whose defaults ask for the bake the bake app makes without options.
  std::string gi = "auto";  // auto | multibounce | iterative | iterative-sparse | temporal | local | off
  std::filesystem::path bakeFile;    // default: bake/<scene file stem>.bounce-bake
  bool rebake = false;
  std::filesystem::path storeFile;   // --gi local; default: bake/<scene file stem>.bounce-store
  uint32_t localPatches = 4096;      // --gi local: the local set's budget N_L
  uint32_t localSwaps = 64;          // --gi local: patches changed per update
  bake::BakeParams bakeParams;
  int iterativeBounces = 3;          // --gi iterative: products with F per frame
  uint32_t samples = 32;             // --gi temporal: samples per patch per frame (1..256)
  float blend = 0.9f;                // --gi temporal: history weight w (0..0.999)
  bool help = false;
  bool testWindowEvents = false;     // tests: resize at frame 3, minimise + restore at 6-7
};

// Throws bounce::Error naming the argument on anything unknown, missing or absurd.
Options parseOptions(const std::vector<std::string>& args);
std::string usage();

}  // namespace bounce::walkthrough
