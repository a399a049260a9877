#pragma once
// How a scene is seen when it does not say otherwise: the camera it starts with, its lights
// (a default sun for a scene without any), its lights along a camera path's keyframes, and
// the near plane. Shared by the engine's renderer and the CPU path tracer, so both see the
// same view; no Vulkan here.
#include <vector>

#include "engine/camera/camera_path.h"
#include "engine/camera/camera_pose.h"
#include "engine/scene/scene.h"

namespace bounce::camera {

// The camera a scene starts with: its first glTF camera, else a view along the longest
// horizontal axis of its bounds from inside them.
CameraPose initialCamera(const scene::Scene& scene);
// The scene's lights, or - for a scene without any light or emitter - one directional
// "sun" from above at 60 degrees, so that it renders at all (said on stderr).
std::vector<scene::Light> initialLights(const scene::Scene& scene);
// `base` with a camera path's light keyframes at time t applied (position, direction,
// intensity multiplier; lights without keyframes unchanged); `base` when path is null.
std::vector<scene::Light> lightsAt(const std::vector<scene::Light>& base, const CameraPath* path, double t);
// The near plane for a scene: a ten-thousandth of its bounds diagonal (ample with reverse-Z).
float nearPlane(const scene::Scene& scene);

}  // namespace bounce::camera
