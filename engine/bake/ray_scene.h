#pragma once
// The render mesh in Embree for form-factor and vertex-gather rays (private to engine/bake;
// form_factors.h): each triangle's patch and side rule, and the alpha test of MASK materials.
#include <embree3/rtcore.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#if defined(__x86_64__) || defined(_M_X64) || defined(__i386__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#define BOUNCE_FF_X86 1
#endif

#include "engine/bake/patches.h"

namespace bounce::bake::rays {

// Per-triangle hit info: the patch in the low 31 bits, this bit when a hit on the back side counts
// too (double-sided material).
constexpr uint32_t kBackCounts = 0x80000000u;
constexpr uint32_t kPatchMask = 0x7fffffffu;

// Throws bounce::Error("form factors: " + what).
[[noreturn]] void fail(const std::string& what);

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};
using DevicePtr = std::unique_ptr<RTCDeviceTy, DeviceDeleter>;
using ScenePtr = std::unique_ptr<RTCSceneTy, SceneDeleter>;

// Throws (fail()) naming `what` if the device reports an error.
void checkDevice(RTCDevice device, const char* what);

// What the alpha-test filter of the masked geometry needs, per primID: the uv of its corners and
// its material's alpha parameters (copied so the filter touches one record and the texels).
struct MaskMaterial {
  float alphaFactor = 1, cutoff = 0.5f;
  const scene::Texture* texture = nullptr;  // null: the factor alone
};
struct MaskTriangle {
  glm::vec2 uv[3];
  uint32_t material;
};
struct MaskData {
  std::vector<MaskMaterial> materials;  // per scene material
  std::vector<MaskTriangle> triangles;  // per primID of the masked geometry
};

// Keeps FTZ/DAZ on while a thread traces (Embree's advice; denormals slow traversal), restoring
// the thread's previous mode afterwards. Every tracing thread sets the same mode, so results stay
// independent of which thread traces a patch.
struct FlushDenormals {
#ifdef BOUNCE_FF_X86
  unsigned saved = _mm_getcsr();
  FlushDenormals() {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FlushDenormals() { _mm_setcsr(saved); }
#endif
};

// The render mesh in Embree with each triangle's patch and side rule (kBackCounts) and the
// alpha test of MASK materials: what form-factor and vertex-gather rays hit.
struct RayScene {
  std::vector<uint32_t> hitInfo[2];
  MaskData mask;
  DevicePtr device;
  ScenePtr rtc;
  const std::vector<uint32_t>* hitInfoById[2] = {nullptr, nullptr};
};

// Builds `out` for the patches of renderScene (the BVH on one thread: the same for any jobs).
void buildRayScene(const scene::Scene& renderScene, const PatchSet& patches, RayScene& out);

}  // namespace bounce::bake::rays
