#pragma once
// Camera path files (--camera-path FILE): JSON keyframes, format documented in
// content/camera-paths/README.md. Every problem throws bounce::Error naming the file, the
// keyframe (or light keyframe) index and the key.
#include <filesystem>
#include <string_view>

#include "engine/camera/camera_path.h"

namespace bounce::camera {

CameraPath loadCameraPath(const std::filesystem::path& path);

// The same from text; sourceName stands for the file in messages.
CameraPath parseCameraPath(std::string_view json, std::string_view sourceName);

}  // namespace bounce::camera
