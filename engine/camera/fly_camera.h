#pragma once
// Interactive fly camera: WASD moves in the view plane, Q/E down/up along world +Y, the mouse
// turns (yaw about world +Y, pitch clamped short of straight up/down, no roll). Knows no
// windowing library: the app fills FlyInput from its key and mouse state each frame.
#include "engine/camera/camera_pose.h"

namespace bounce::camera {

struct FlyInput {
  bool forward = false, back = false;  // W, S
  bool left = false, right = false;    // A, D
  bool down = false, up = false;       // Q, E
  bool fast = false;                   // e.g. Shift
  double lookDx = 0.0;  // mouse motion since the last update, pixels, +x to the right
  double lookDy = 0.0;  // pixels, +y down the window (as windowing systems report it)
};

struct FlySettings {
  float unitsPerSecond = 1.0f;
  float fastFactor = 4.0f;
  float radiansPerPixel = 0.003f;
  float maxPitch = glm::radians(89.0f);
};

class FlyCamera {
 public:
  // sceneSize (e.g. the bounding box diagonal) sets the speed: the camera crosses it in about
  // five seconds, whatever the scene's units.
  FlyCamera(const CameraPose& start, float sceneSize);

  void update(double dt, const FlyInput& input);
  CameraPose pose() const;

  float yaw() const { return yaw_; }      // radians; 0 looks down -Z, positive turns left
  float pitch() const { return pitch_; }  // radians; positive looks up
  FlySettings& settings() { return settings_; }

 private:
  glm::quat orientation() const;

  glm::vec3 position_;
  float yaw_ = 0.0f, pitch_ = 0.0f;
  float yfov_;
  FlySettings settings_;
};

}  // namespace bounce::camera
