#include "engine/camera/camera_path.h"

#include <cassert>
#include <cmath>

#include "engine/camera/spline.h"

namespace bounce::camera {
namespace {

template <typename Key>
std::vector<double> keyTimes(const std::vector<Key>& keys) {
  std::vector<double> times;
  times.reserve(keys.size());
  for (const Key& k : keys) {
    assert(std::isfinite(k.time));
    assert(times.empty() || k.time > times.back());
    times.push_back(k.time);
  }
  return times;
}

// Segment parameter after the time warp of that segment (none for a single key).
SegmentParam warped(SegmentParam at, const std::vector<glm::dvec2>& slopes) {
  if (slopes.empty()) return at;
  return {at.segment, warp(slopes[at.segment], at.u)};
}

}  // namespace

CameraPath::CameraPath(std::vector<CameraKeyframe> keyframes,
                       std::map<uint32_t, std::vector<LightKeyframe>> lights)
    : keyframes_(std::move(keyframes)), times_(keyTimes(keyframes_)) {
  assert(!keyframes_.empty());
  for (const CameraKeyframe& k : keyframes_) {
    assert(k.pose.yfov > 0.0f && k.pose.yfov < glm::pi<float>());
    positions_.push_back(glm::dvec3(k.pose.position));
    rotations_.push_back(glm::normalize(glm::dquat(k.pose.orientation)));
  }
  alignHemispheres(rotations_);
  controls_ = squadControls(rotations_);
  positionWarp_ = timeWarpSlopes(times_, centripetalKnots(positions_));
  std::vector<double> keyIndex(times_.size());
  for (size_t i = 0; i < keyIndex.size(); ++i) keyIndex[i] = double(i);  // squad's knots
  rotationWarp_ = timeWarpSlopes(times_, keyIndex);

  for (auto& [index, keys] : lights) {
    assert(!keys.empty());
    LightTrack track;
    track.times = keyTimes(keys);
    for (LightKeyframe& k : keys) {
      if (k.pose.direction) *k.pose.direction = glm::normalize(*k.pose.direction);
      assert(k.pose.position.has_value() == keys[0].pose.position.has_value());
      assert(k.pose.direction.has_value() == keys[0].pose.direction.has_value());
      assert(k.pose.intensity.has_value() == keys[0].pose.intensity.has_value());
      track.positions.push_back(glm::dvec3(k.pose.position.value_or(glm::vec3(0.0f))));
    }
    track.positionWarp = timeWarpSlopes(track.times, centripetalKnots(track.positions));
    track.keys = std::move(keys);
    lights_.emplace(index, std::move(track));
  }
}

CameraPose CameraPath::evaluate(double t) const {
  const SegmentParam at = locate(times_, t);
  CameraPose pose;
  pose.position = glm::vec3(catmullRom(positions_, warped(at, positionWarp_)));
  pose.orientation =
      glm::quat(glm::normalize(squad(rotations_, controls_, warped(at, rotationWarp_))));
  const CameraPose& a = keyframes_[at.segment].pose;
  const CameraPose& b = keyframes_[std::min(at.segment + 1, keyframes_.size() - 1)].pose;
  pose.yfov = float((1.0 - at.u) * a.yfov + at.u * b.yfov);
  return pose;
}

double CameraPath::timeAtFrame(uint64_t frame, uint64_t frameCount) const {
  if (frameCount <= 1) return startTime();
  const double fraction = double(std::min(frame, frameCount - 1)) / double(frameCount - 1);
  return startTime() + fraction * duration();
}

CameraPose CameraPath::evaluateAtFrame(uint64_t frame, uint64_t frameCount) const {
  return evaluate(timeAtFrame(frame, frameCount));
}

std::optional<LightPose> CameraPath::evaluateLight(uint32_t lightIndex, double t) const {
  auto it = lights_.find(lightIndex);
  if (it == lights_.end()) return std::nullopt;
  const LightTrack& track = it->second;
  const SegmentParam at = locate(track.times, t);
  const LightPose& a = track.keys[at.segment].pose;
  const LightPose& b = track.keys[std::min(at.segment + 1, track.keys.size() - 1)].pose;

  LightPose pose;
  if (a.position)
    pose.position = glm::vec3(catmullRom(track.positions, warped(at, track.positionWarp)));
  if (a.direction)
    pose.direction = glm::vec3(slerpDirection(glm::dvec3(*a.direction), glm::dvec3(*b.direction), at.u));
  if (a.intensity) pose.intensity = float((1.0 - at.u) * *a.intensity + at.u * *b.intensity);
  return pose;
}

std::vector<uint32_t> CameraPath::lightIndices() const {
  std::vector<uint32_t> indices;
  for (const auto& [index, track] : lights_) indices.push_back(index);
  return indices;
}

const std::vector<LightKeyframe>* CameraPath::lightKeyframes(uint32_t lightIndex) const {
  auto it = lights_.find(lightIndex);
  return it == lights_.end() ? nullptr : &it->second.keys;
}

}  // namespace bounce::camera
