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

const char* kImages[5] = {"full.exr", "direct.exr", "indirect.exr", "even.exr", "odd.exr"};

// (a n + b m) / (n + m) per pixel: two renders of disjoint samples as one.
image::ImageRGBA32F weighted(const image::ImageRGBA32F& a, uint32_t n, const image::ImageRGBA32F& b, uint32_t m) {
  if (n == 0) return b;
  if (m == 0) return a;
  image::ImageRGBA32F out = a;
  const double wa = double(n) / double(n + m), wb = double(m) / double(n + m);
  for (size_t i = 0; i < out.pixels.size(); ++i) out.pixels[i] = float(wa * a.pixels[i] + wb * b.pixels[i]);
  return out;
}

// The cached images and sample counts of out.dir into out; throws bounce::Error for a file
// that is missing, malformed or of another size than w x h.
void loadCached(ReferenceImages& out, uint32_t w, uint32_t h) {
  unsigned n = 0, even = 0, odd = 0;
  const std::string counts = readText(out.dir / "samples.txt");
  if (std::sscanf(counts.c_str(), "samples %u even %u odd %u", &n, &even, &odd) != 3 || n == 0 || even + odd != n)
    throw Error((out.dir / "samples.txt").string() + ": missing or malformed");
  image::ImageRGBA32F* images[5] = {&out.full, &out.direct, &out.indirect, &out.halves[0], &out.halves[1]};
  for (int i = 0; i < 5; ++i) {
    *images[i] = image::readExr(out.dir / kImages[i]);
    if (images[i]->width != w || images[i]->height != h)
      throw Error((out.dir / kImages[i]).string() + ": size " + std::to_string(images[i]->width) + "x" +
                  std::to_string(images[i]->height) + ", expected " + std::to_string(w) + "x" + std::to_string(h));
  }
  out.spp = n;
  out.halfSpp[0] = even;
  out.halfSpp[1] = odd;
  out.cached = true;
}

// The render's samples weighted into those of out (the render continues them).
void addSamples(ReferenceImages& out, const pathtrace::PathTraceResult& r) {
  const uint32_t n = out.spp, m = r.samples;
  out.full = weighted(out.full, n, r.full, m);
  out.direct = weighted(out.direct, n, r.direct, m);
  out.indirect = weighted(out.indirect, n, r.indirect, m);
  for (int k = 0; k < 2; ++k) {
    out.halves[k] = weighted(out.halves[k], out.halfSpp[k], r.halves[k], r.halfSamples[k]);
    out.halfSpp[k] += r.halfSamples[k];
  }
  out.spp = n + m;
  out.renderedSpp = m;
  out.seconds = r.seconds;
}

// Writes out's images and texts into a temporary folder renamed into place: a crash or Ctrl-C
// while writing never leaves a half-written reference that a later run would trust.
void store(const ReferenceImages& out) {
  const std::filesystem::path tmp = out.dir.string() + ".tmp";
  std::error_code ec;
  std::filesystem::remove_all(tmp, ec);
  std::filesystem::create_directories(tmp, ec);
  if (ec) throw Error(tmp.string() + ": cannot create the reference cache folder (" + ec.message() + ")");
  const image::ImageRGBA32F* images[5] = {&out.full, &out.direct, &out.indirect, &out.halves[0], &out.halves[1]};
  for (int i = 0; i < 5; ++i) image::writeExr(tmp / kImages[i], *images[i]);
  for (const auto& [file, text] :
       {std::pair<const char*, std::string>{"key.txt", out.key},
        {"samples.txt", "samples " + std::to_string(out.spp) + " even " + std::to_string(out.halfSpp[0]) + " odd " +
                            std::to_string(out.halfSpp[1]) + "\n"}}) {
    std::ofstream f(tmp / file, std::ios::binary);
    f << text;
    if (!f) throw Error((tmp / file).string() + ": cannot write");
  }
  std::filesystem::remove_all(out.dir, ec);
  std::filesystem::rename(tmp, out.dir, ec);
  if (ec) throw Error(out.dir.string() + ": cannot store the reference (" + ec.message() + ")");
}

}  // namespace

std::string referenceKey(const ReferenceRequest& r) {
  if (!r.scene) throw Error("reference request without a scene");
  std::ostringstream k;
  k << "path tracer revision " << kPathTracerRevision << "\ncache layout " << kReferenceCacheLayout << "\n";
  k << "scene " << std::hex << r.sceneHash << std::dec << "\n";
  k << "camera " << hex(r.camera.position) << " " << hex(r.camera.orientation.w) << " "
    << hex(r.camera.orientation.x) << " " << hex(r.camera.orientation.y) << " " << hex(r.camera.orientation.z)
    << " " << hex(r.camera.yfov) << "\n";
  for (const scene::Light& l : r.lights)
    k << "light " << int(l.type) << " " << hex(l.color) << " " << hex(l.intensity) << " " << hex(l.position) << " "
      << hex(l.direction) << " " << hex(l.range) << " " << hex(l.innerConeAngle) << " " << hex(l.outerConeAngle)
      << " " << hex(l.extentU) << " " << hex(l.extentV) << "\n";
  const pathtrace::PathTraceSettings& s = r.settings;
  k << "size " << s.width << "x" << s.height << "\nbounces " << s.maxBounces << "\nroulette " << s.rrStart
    << "\nseed " << s.seed << "\njitter " << s.jitter << "\ntexture footprint " << s.textureFootprint << "\n";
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
  std::string why = "not cached";
  if (std::filesystem::exists(out.dir / "key.txt")) {
    if (readText(out.dir / "key.txt") != out.key) {
      why = "another reference has its hash";
    } else {
      try {
        loadCached(out, request.settings.width, request.settings.height);
        if (out.spp >= request.settings.spp) {
          if (log) *log = out.dir.string() + ": cached reference loaded (" + std::to_string(out.spp) + " spp)";
          return out;
        }
        why = "cached with " + std::to_string(out.spp) + " spp, continued";
      } catch (const std::exception& e) {
        why = std::string("unusable (") + e.what() + ")";
        ReferenceImages fresh;
        fresh.key = out.key;
        fresh.dir = out.dir;
        out = std::move(fresh);
      }
    }
  }
  // Render the missing samples, then store them with those cached.
  const pathtrace::PathTracer tracer(*request.scene);
  pathtrace::PathTraceSettings settings = request.settings;
  settings.firstSample = out.spp;
  settings.spp = request.settings.spp - out.spp;
  const pathtrace::PathTraceResult r = tracer.render(request.camera, request.lights, settings, progress, cancel);
  if (r.samples > 0) {
    addSamples(out, r);
    store(out);
  }
  if (r.cancelled) throw bake::Cancelled();
  if (log) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "; rendered %u spp in %.1f s (%u in all)", r.samples, r.seconds, out.spp);
    *log = out.dir.string() + ": " + why + buf;  // `why` may hold long paths: not through the buffer
  }
  return out;
}

}  // namespace bounce::bench
