#pragma once
// Command line of the walkthrough app.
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
  // Radiosity GI (issue 3): method, bake file and bake parameters.
  std::string gi = "auto";  // auto | multibounce | iterative | iterative-sparse | temporal | off
  std::filesystem::path bakeFile;    // default: bake/<scene file stem>.bounce-bake
  bool rebake = false;
  uint32_t patches = 1024;           // target patch count (when patchSize is 0)
  float patchSize = 0;               // scene units
  uint32_t rays = 1024;              // form-factor rays per patch
  uint32_t vertexGather = 0;         // rays per render vertex of the vertex gather; 0: none
  int bounces = -1;                  // -1: infinite
  std::string compression = "block16";
  float dropBudget = bake::BakeParams{}.dropBudget;  // share of a patch's light dropped blocks may carry
  bake::FirstBounce firstBounce = bake::FirstBounce::Auto;  // --first-bounce
  bool senderSamples = true;                                // --sender-samples
  int iterativeBounces = 3;          // --gi iterative: products with F per frame
  uint32_t samples = 32;             // --gi temporal: samples per patch per frame (1..256)
  float blend = 0.9f;                // --gi temporal: history weight w (0..0.999)
  unsigned jobs = 0;                 // bake threads (0: all cores)
  bool help = false;
  bool testWindowEvents = false;     // tests: resize at frame 3, minimise + restore at 6-7
};

// Throws bounce::Error naming the argument on anything unknown, missing or absurd.
Options parseOptions(const std::vector<std::string>& args);
const char* usage();

}  // namespace bounce::walkthrough
