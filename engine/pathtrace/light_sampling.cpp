#include "engine/pathtrace/light_sampling.h"

#include <cmath>
#include <limits>
#include <string>

#include "engine/error.h"
#include "engine/pathtrace/path_integrator.h"

namespace bounce::pathtrace {

std::vector<LightInfo> prepareLights(const std::vector<scene::Light>& lights) {
  std::vector<LightInfo> out;
  for (size_t i = 0; i < lights.size(); ++i) {
    const scene::Light& l = lights[i];
    const std::string what = "light " + std::to_string(i) + " (" + l.name + ")";
    if (!finite(l.color) || !std::isfinite(l.intensity) || !finite(l.position) || !std::isfinite(l.range))
      throw Error(what + ": non-finite colour, intensity, position or range");
    LightInfo li{};
    li.type = l.type;
    li.radiance = l.color * l.intensity;
    li.position = l.position;
    li.range = l.range;
    li.cosOuter = std::cos(l.outerConeAngle);
    li.cosInner = std::cos(l.innerConeAngle);
    if (l.type != scene::LightType::Point) {
      const float len = glm::length(l.direction);
      if (!std::isfinite(len) || !(len > 0)) throw Error(what + ": its direction has zero length or is not finite");
      li.direction = l.direction / len;
    }
    if (l.type == scene::LightType::Area) {
      if (!finite(l.extentU) || !finite(l.extentV)) throw Error(what + ": non-finite extents");
      li.u = l.extentU;
      li.v = l.extentV;
      li.area = l.area();
      if (!(li.area > 0)) continue;  // a degenerate quad emits nothing
    }
    if (li.radiance == glm::vec3(0)) continue;
    out.push_back(li);
  }
  return out;
}

void Tracer::lightSamples(const PathTracer::Impl::Hit& h, uint32_t index, Path& path, Scratch& sc) const {
  const glm::vec3 origin = h.p + h.ng * offset;
  const glm::vec3 scale = path.beta * h.albedo * (1.0f / kPi);
  for (const LightInfo& l : lights) {
    glm::vec3 dir;
    float tfar, weight;  // weight: irradiance factor before the receiver's cosine
    if (l.type == scene::LightType::Directional) {
      dir = -l.direction;
      tfar = std::numeric_limits<float>::infinity();
      weight = 1;
    } else {
      glm::vec3 target = l.position;
      if (l.type == scene::LightType::Area) {
        const float s = path.rng.next() * 2 - 1, t = path.rng.next() * 2 - 1;
        target = l.position + s * l.u + t * l.v;
      }
      const glm::vec3 toLight = target - h.p;
      const float d2 = std::max(glm::dot(toLight, toLight), 1e-12f);
      const float d = std::sqrt(d2);
      dir = toLight / d;
      if (l.type == scene::LightType::Area) {
        const float cosLight = -glm::dot(l.direction, dir);  // one-sided emitter
        if (cosLight <= 0) continue;
        weight = cosLight * l.area / d2;
      } else {
        weight = rangeFalloff(d, l.range) / d2;
        if (l.type == scene::LightType::Spot) {
          const float cd = glm::dot(-dir, l.direction);
          const float t = std::clamp((cd - l.cosOuter) / std::max(l.cosInner - l.cosOuter, 1e-4f), 0.0f, 1.0f);
          weight *= t * t;
        }
      }
      tfar = glm::length(target - origin) - offset;
      if (!(tfar > 0)) tfar = 0;
    }
    const float cosSurface = glm::dot(h.ns, dir);
    if (cosSurface <= 0 || glm::dot(h.ng, dir) <= 0 || !(weight > 0)) continue;
    sc.shadows.emplace_back();
    setRay(sc.shadows.back(), origin, dir, 0.0f, tfar);
    sc.refs.push_back({index, path.bounce == 0, scale * l.radiance * (weight * cosSurface)});
    if (path.bounce == 0) ++path.shadowRays;
  }
}

}  // namespace bounce::pathtrace
