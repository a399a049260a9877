#pragma once
// Area lights from emissive quads: two world-space triangles that form a parallelogram become
// one Light of type Area. Radiosity and the direct-light pass treat it as a uniform Lambertian
// emitter of radiance color * intensity over the parallelogram, emitting to the side its
// triangles face (counter-clockwise front).
#include "engine/scene/scene.h"

#include <optional>
#include <string>

namespace bounce::scene {

// `indices` holds 6 indices into `vertices` (two triangles). Returns the light, with
// direction = unit front-face normal and cross(extentU, extentV) along it, or nullopt and
// a reason in `why` if the triangles are not a planar parallelogram with matching facing.
std::optional<Light> areaLightFromQuad(const Vertex* vertices, const uint32_t* indices,
                                       size_t indexCount, glm::vec3 radiance, std::string* why);

}  // namespace bounce::scene
