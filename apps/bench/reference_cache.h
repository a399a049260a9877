#pragma once
// Path-traced references for the sweep, cached on disk: a reference is identified by
// everything its pixels depend on - the scene's content hash, the camera, the lights, the
// image size, bounce limit, seed and the path tracer's revision - as a canonical text; its
// 64-bit hash names the cache folder, and the text is stored with the images and compared in
// full on load, so a hash collision or a changed input can never return another scene's
// reference. The samples per pixel are not part of the identity: the folder holds the samples
// 0..n-1 of that render, and a request for more continues it (samples n..spp-1, weighted in),
// one for fewer uses the n cached. An interrupted render keeps its completed passes (the next
// request continues from them). Every write goes to a temporary folder renamed into place; a
// folder whose images are missing, unreadable or the wrong size is reported and rendered
// again. With the images the folder keeps the full image of the even- and of the odd-numbered
// samples: two independent half-sample renders, whose SSIM against each other is the noise
// floor of every comparison with this reference.
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/camera/camera_pose.h"
#include "engine/image/image.h"
#include "engine/pathtrace/path_tracer.h"
#include "engine/scene/scene.h"

namespace bounce::bench {

// Bump when engine/pathtrace changes what it renders: older cached references become misses.
inline constexpr int kPathTracerRevision = 2;  // 2: camera-ray textures over the mip chain (5d4aa2f)
// Bump when the folder's layout changes (3: samples.txt and the even/odd halves).
inline constexpr int kReferenceCacheLayout = 3;

struct ReferenceRequest {
  const scene::Scene* scene = nullptr;
  uint64_t sceneHash = 0;  // scene::hashScene(*scene): the caller has it (the bakes need it too)
  camera::CameraPose camera;
  std::vector<scene::Light> lights;
  pathtrace::PathTraceSettings settings;  // jobs is not part of the identity
};

struct ReferenceImages {
  image::ImageRGBA32F full, direct, indirect;  // scene-linear
  image::ImageRGBA32F halves[2];  // full image of the even / odd samples
  uint32_t spp = 0;               // samples in the images (may exceed the request: see above)
  uint32_t halfSpp[2] = {0, 0};
  uint32_t renderedSpp = 0;       // of those, rendered by this call
  double seconds = 0;  // of the render (0 when loaded)
  bool cached = false;
  std::string key;             // the canonical text
  std::filesystem::path dir;   // the cache folder
};

// The canonical identity text of a request (one "name value" line per input; not spp).
std::string referenceKey(const ReferenceRequest& request);

// From `cacheDir` if present and valid, else path-traced (with `progress`) and stored.
// What happened goes to `log` as one line. Throws bake::Cancelled when `cancel` is set during
// the render (after storing the completed passes), bounce::Error when the cache cannot be
// written (naming the folder).
ReferenceImages loadOrRenderReference(const std::filesystem::path& cacheDir, const ReferenceRequest& request,
                                      const pathtrace::ProgressFn& progress, const std::atomic<bool>* cancel,
                                      std::string* log);

}  // namespace bounce::bench
