#include "engine/scene/gltf_punctual.h"

#include "engine/scene/load_context.h"

#include <cmath>

namespace bounce::scene::detail {
namespace {

bool finite(double x) { return finiteAsFloat(x); }

// World position and unit -Z / +Y axes of a node; throws if the transform collapses them.
struct Frame {
  glm::vec3 position, forward, up;
};

Frame nodeFrame(const glm::mat4& world, const std::string& nodePath, const LoadContext& ctx) {
  glm::vec3 forward = glm::vec3(world * glm::vec4(0, 0, -1, 0));
  glm::vec3 up = glm::vec3(world * glm::vec4(0, 1, 0, 0));
  float fl = glm::length(forward);
  if (!(fl > 0) || !std::isfinite(fl)) ctx.fail(nodePath, "the node transform has no forward direction");
  forward /= fl;
  up -= glm::dot(up, forward) * forward;  // Gram-Schmidt against shear
  float ul = glm::length(up);
  if (!(ul > 0) || !std::isfinite(ul)) ctx.fail(nodePath, "the node transform has no up direction");
  return {glm::vec3(world[3]), forward, up / ul};
}

}  // namespace

std::optional<Camera> placeCamera(const tinygltf::Model& model, int index, const glm::mat4& world,
                                  const std::string& nodePath, const LoadContext& ctx) {
  if (index < 0 || size_t(index) >= model.cameras.size())
    ctx.fail(nodePath + ".camera", "camera " + std::to_string(index) + " does not exist (" +
                                       std::to_string(model.cameras.size()) + " cameras)");
  const tinygltf::Camera& gc = model.cameras[size_t(index)];
  const std::string path = indexed("cameras", size_t(index));
  if (gc.type != "perspective") {
    ctx.warn(path, "camera type '" + gc.type + "' is not supported (perspective only); camera skipped");
    return std::nullopt;
  }
  const tinygltf::PerspectiveCamera& p = gc.perspective;
  if (!finite(p.yfov) || !(p.yfov > 0) || !(p.yfov < M_PI))
    ctx.fail(path + ".perspective.yfov", "must be in (0, pi)");
  if (!finite(p.znear) || !(p.znear > 0)) ctx.fail(path + ".perspective.znear", "must be > 0");
  if (!finite(p.zfar) || (p.zfar != 0 && !(p.zfar > p.znear)))
    ctx.fail(path + ".perspective.zfar", "must be greater than znear");
  if (!finite(p.aspectRatio) || p.aspectRatio < 0)
    ctx.fail(path + ".perspective.aspectRatio", "must be > 0");
  Frame f = nodeFrame(world, nodePath, ctx);
  Camera c;
  c.name = gc.name.empty() ? path : gc.name;
  c.position = f.position;
  c.forward = f.forward;
  c.up = f.up;
  c.yfov = float(p.yfov);
  c.aspect = float(p.aspectRatio);
  c.znear = float(p.znear);
  c.zfar = float(p.zfar);
  return c;
}

std::optional<Light> placePunctualLight(const tinygltf::Model& model, const tinygltf::Node& node,
                                        const glm::mat4& world, const std::string& nodePath,
                                        const LoadContext& ctx) {
  auto ext = node.extensions.find("KHR_lights_punctual");
  if (ext == node.extensions.end()) return std::nullopt;
  const std::string refPath = nodePath + ".extensions.KHR_lights_punctual.light";
  if (!ext->second.IsObject() || !ext->second.Has("light") || !ext->second.Get("light").IsInt())
    ctx.fail(refPath, "missing or not an integer");
  int index = ext->second.Get("light").Get<int>();
  if (index < 0 || size_t(index) >= model.lights.size())
    ctx.fail(refPath, "light " + std::to_string(index) + " does not exist (" +
                          std::to_string(model.lights.size()) + " lights)");
  const tinygltf::Light& gl = model.lights[size_t(index)];
  const std::string path = "extensions.KHR_lights_punctual.lights[" + std::to_string(index) + "]";

  Light l;
  if (gl.type == "point") l.type = LightType::Point;
  else if (gl.type == "spot") l.type = LightType::Spot;
  else if (gl.type == "directional") l.type = LightType::Directional;
  else ctx.fail(path + ".type", "unknown light type '" + gl.type + "'");
  l.name = gl.name.empty() ? path : gl.name;
  if (!gl.color.empty()) {
    if (gl.color.size() != 3 || !finite(gl.color[0]) || !finite(gl.color[1]) || !finite(gl.color[2]) ||
        gl.color[0] < 0 || gl.color[1] < 0 || gl.color[2] < 0)
      ctx.fail(path + ".color", "expected 3 finite numbers >= 0");
    l.color = glm::vec3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
  }
  if (!finite(gl.intensity) || gl.intensity < 0) ctx.fail(path + ".intensity", "must be finite and >= 0");
  l.intensity = float(gl.intensity);
  glm::vec3 radiant = l.color * l.intensity;
  if (!std::isfinite(radiant.r + radiant.g + radiant.b)) ctx.fail(path, "color * intensity overflows a float");
  if (!finite(gl.range) || gl.range < 0) ctx.fail(path + ".range", "must be finite and >= 0");
  l.range = float(gl.range);
  if (l.type == LightType::Spot) {
    double inner = gl.spot.innerConeAngle, outer = gl.spot.outerConeAngle;
    if (!finite(inner) || !finite(outer) || inner < 0 || !(inner < outer) || outer > M_PI / 2 + 1e-6)
      ctx.fail(path + ".spot", "cone angles must satisfy 0 <= inner < outer <= pi/2");
    l.innerConeAngle = float(inner);
    l.outerConeAngle = float(outer);
  }
  l.position = glm::vec3(world[3]);
  if (l.type != LightType::Point) l.direction = nodeFrame(world, nodePath, ctx).forward;
  return l;
}

}  // namespace bounce::scene::detail
