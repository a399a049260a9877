// Layouts and constants shared by GLSL and C++. Included by every shader and by passes/.
#ifndef BOUNCE_SHADERS_SHARED_H
#define BOUNCE_SHADERS_SHARED_H

#ifdef __cplusplus
#include <glm/glm.hpp>
namespace bounce::gpu {
using vec2 = glm::vec2;
using vec3 = glm::vec3;
using vec4 = glm::vec4;
using mat4 = glm::mat4;
using uint = uint32_t;
#define BOUNCE_SHARED_END }
#else
#define BOUNCE_SHARED_END
#endif

BOUNCE_SHARED_END
#endif
