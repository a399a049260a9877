#include "apps/bench/reference_cache.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "engine/bake/progress.h"
#include "engine/error.h"
#include "engine/image/image_io.h"

namespace bounce::bench {
namespace {

// Floats as exact hexadecimal (%a): the key changes when any bit of an input does.
std::string hex(float v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%a", double(v));
  return buf;
}
std::string hex(const glm::vec3& v) { return hex(v.x) + " " + hex(v.y) + " " + hex(v.z); }

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string readText(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return f ? ss.str() : std::string();
}

const char* kImages[3] = {"full.exr", "direct.exr", "indirect.exr"};

}  // namespace

std::string referenceKey(const ReferenceRequest& r) {
  if (!r.scene) throw Error("reference request without a scene");
  std::ostringstream k;
  k << "path tracer revision " << kPathTracerRevision << "\n";
  k << "scene " << std::hex << r.sceneHash << std::dec << "\n";
  k << "camera " << hex(r.camera.position) << " " << hex(r.camera.orientation.w) << " "
    << hex(r.camera.orientation.x) << " " << hex(r.camera.orientation.y) << " " << hex(r.camera.orientation.z)
    << " " << hex(r.camera.yfov) << "\n";
  for (const scene::Light& l : r.lights)
    k << "light " << int(l.type) << " " << hex(l.color) << " " << hex(l.intensity) << " " << hex(l.position) << " "
      << hex(l.direction) << " " << hex(l.range) << " " << hex(l.innerConeAngle) << " " << hex(l.outerConeAngle)
      << " " << hex(l.extentU) << " " << hex(l.extentV) << "\n";
  const pathtrace::PathTraceSettings& s = r.settings;
  k << "size " << s.width << "x" << s.height << "\nspp " << s.spp << "\nbounces " << s.maxBounces
    << "\nroulette " << s.rrStart << "\nseed " << s.seed << "\njitter " << s.jitter << "\n";
  return k.str();
}

ReferenceImages loadOrRenderReference(const std::filesystem::path& cacheDir, const ReferenceRequest& request,
                                      const pathtrace::ProgressFn& progress, const std::atomic<bool>* cancel,
                                      std::string* log) {
  ReferenceImages out;
  out.key = referenceKey(request);
  char name[32];
  std::snprintf(name, sizeof name, "%016llx", (unsigned long long)fnv1a(out.key));
  out.dir = cacheDir / name;
  const uint32_t w = request.settings.width, h = request.settings.height;
  std::string why = "not cached";
  if (std::filesystem::exists(out.dir / "key.txt")) {
    if (readText(out.dir / "key.txt") != out.key) {
      why = "another reference has its hash";
    } else {
      try {
        image::ImageRGBA32F* images[3] = {&out.full, &out.direct, &out.indirect};
        for (int i = 0; i < 3; ++i) {
          *images[i] = image::readExr(out.dir / kImages[i]);
          if (images[i]->width != w || images[i]->height != h)
            throw Error((out.dir / kImages[i]).string() + ": size " + std::to_string(images[i]->width) + "x" +
                        std::to_string(images[i]->height) + ", expected " + std::to_string(w) + "x" +
                        std::to_string(h));
        }
        out.spp = request.settings.spp;
        out.cached = true;
        if (log) *log = out.dir.string() + ": cached reference loaded";
        return out;
      } catch (const std::exception& e) {
        why = std::string("unusable (") + e.what() + ")";
      }
    }
  }
  // Render, then write into a temporary folder renamed into place: a crash or Ctrl-C while
  // writing never leaves a half-written reference that a later run would trust.
  const pathtrace::PathTracer tracer(*request.scene);
  const pathtrace::PathTraceResult r = tracer.render(request.camera, request.lights, request.settings, progress, cancel);
  if (r.cancelled) throw bake::Cancelled();
  out.full = r.full;
  out.direct = r.direct;
  out.indirect = r.indirect;
  out.spp = r.samples;
  out.seconds = r.seconds;
  const std::filesystem::path tmp = out.dir.string() + ".tmp";
  std::error_code ec;
  std::filesystem::remove_all(tmp, ec);
  std::filesystem::create_directories(tmp, ec);
  if (ec) throw Error(tmp.string() + ": cannot create the reference cache folder (" + ec.message() + ")");
  image::writeExr(tmp / kImages[0], out.full);
  image::writeExr(tmp / kImages[1], out.direct);
  image::writeExr(tmp / kImages[2], out.indirect);
  {
    std::ofstream f(tmp / "key.txt", std::ios::binary);
    f << out.key;
    if (!f) throw Error((tmp / "key.txt").string() + ": cannot write");
  }
  std::filesystem::remove_all(out.dir, ec);
  std::filesystem::rename(tmp, out.dir, ec);
  if (ec) throw Error(out.dir.string() + ": cannot store the reference (" + ec.message() + ")");
  if (log) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "; rendered %u spp in %.1f s", r.samples, r.seconds);
    *log = out.dir.string() + ": " + why + buf;  // `why` may hold long paths: not through the buffer
  }
  return out;
}

}  // namespace bounce::bench
