#pragma once
// A timed camera path (and optional light tracks) for scripted walkthroughs and benchmarks.
// Position follows a centripetal Catmull-Rom spline through the keyframes, orientation a
// squad quaternion spline, both C1 in time (see spline.h); field of view is linear. Times outside the keyframe
// range clamp to the first/last keyframe. Files: camera_path_file.h, and the format in
// content/camera-paths/README.md.
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "engine/camera/camera_pose.h"

namespace bounce::camera {

struct CameraKeyframe {
  double time = 0.0;  // seconds
  CameraPose pose;
};

// A light's state at one time. Which fields are set is the same for every keyframe of one
// light (a point light moves, a directional light turns, either may change intensity).
struct LightPose {
  std::optional<glm::vec3> position;
  std::optional<glm::vec3> direction;  // unit length
  std::optional<float> intensity;      // multiplier on the scene light's own intensity
};

struct LightKeyframe {
  double time = 0.0;
  LightPose pose;
};

class CameraPath {
 public:
  // Keyframes: at least one, strictly increasing times, unit orientations, fov in (0, pi).
  // Light tracks (keyed by the scene's light index): the same rules, plus consistent fields.
  // Files are validated with messages by loadCameraPath; here these are asserted.
  explicit CameraPath(std::vector<CameraKeyframe> keyframes,
                      std::map<uint32_t, std::vector<LightKeyframe>> lights = {});

  CameraPose evaluate(double t) const;
  // Frame 0 is at startTime(), frame frameCount-1 at endTime(), evenly spaced between.
  CameraPose evaluateAtFrame(uint64_t frame, uint64_t frameCount) const;
  // nullopt when the path has no keyframes for that light.
  std::optional<LightPose> evaluateLight(uint32_t lightIndex, double t) const;

  double startTime() const { return times_.front(); }
  double endTime() const { return times_.back(); }
  double duration() const { return endTime() - startTime(); }
  double timeAtFrame(uint64_t frame, uint64_t frameCount) const;

  const std::vector<CameraKeyframe>& keyframes() const { return keyframes_; }
  std::vector<uint32_t> lightIndices() const;
  const std::vector<LightKeyframe>* lightKeyframes(uint32_t lightIndex) const;

 private:
  struct LightTrack {
    std::vector<LightKeyframe> keys;
    std::vector<double> times;
    std::vector<glm::dvec3> positions;
    std::vector<glm::dvec2> positionWarp;
  };

  std::vector<CameraKeyframe> keyframes_;
  std::vector<double> times_;
  std::vector<glm::dvec3> positions_;
  std::vector<glm::dquat> rotations_;  // hemisphere-aligned keys
  std::vector<glm::dquat> controls_;   // squad inner controls
  std::vector<glm::dvec2> positionWarp_, rotationWarp_;  // per segment, see spline.h
  std::map<uint32_t, LightTrack> lights_;
};

}  // namespace bounce::camera
