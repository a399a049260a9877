#include "engine/camera/camera_path_file.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "engine/error.h"

namespace bounce::camera {
namespace {

using Json = nlohmann::json;

// Names the file and the element being read in every message.
struct Reader {
  std::string source;  // "camera path 'FILE'"
  std::string where;   // "keyframe 3"

  [[noreturn]] void fail(const std::string& problem) const {
    throw Error(source + ": " + (where.empty() ? "" : where + ": ") + problem);
  }

  void onlyKeys(const Json& object, std::initializer_list<std::string_view> allowed) const {
    for (const auto& [key, value] : object.items()) {
      bool known = key == "comment";  // free-form notes are allowed everywhere
      for (std::string_view a : allowed) known = known || key == a;
      if (!known) fail("unknown key '" + key + "'");
    }
  }

  float finiteFloat(const Json& value, const std::string& what) const {
    if (!value.is_number()) fail("'" + what + "' must be a number");
    const float f = float(value.get<double>());
    if (!std::isfinite(f)) fail("'" + what + "' is not a finite number");
    return f;
  }

  double time(const Json& object) const {
    if (!object.contains("t")) fail("missing 't' (time in seconds)");
    if (!object["t"].is_number()) fail("'t' must be a number");
    const double t = object["t"].get<double>();
    if (!std::isfinite(t)) fail("'t' is not a finite number");
    return t;
  }

  glm::vec3 vec3(const Json& value, const std::string& what) const {
    if (!value.is_array() || value.size() != 3) fail("'" + what + "' must be an array [x, y, z]");
    glm::vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = finiteFloat(value[i], what);
    return v;
  }

  glm::vec3 nonZeroVec3(const Json& value, const std::string& what) const {
    glm::vec3 v = vec3(value, what);
    if (!(glm::length(v) > 0.0f)) fail("'" + what + "' has zero length");
    return v;
  }
};

// A time as people write it in messages: 2.5, not 2.500000.
std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string describeFields(const LightPose& p) {
  std::string s;
  for (auto [set, name] : {std::pair{p.position.has_value(), "position"},
                           std::pair{p.direction.has_value(), "direction"},
                           std::pair{p.intensity.has_value(), "intensity"}})
    if (set) s += (s.empty() ? "" : ", ") + std::string(name);
  return "{" + s + "}";
}

CameraKeyframe readKeyframe(const Reader& r, const Json& k, const CameraKeyframe* previous) {
  if (!k.is_object()) r.fail("must be an object");
  r.onlyKeys(k, {"t", "position", "target", "forward", "up", "yfov_deg"});

  CameraKeyframe key;
  key.time = r.time(k);
  if (previous && !(key.time > previous->time))
    r.fail("time " + number(key.time) + " is not after the previous keyframe's " +
           number(previous->time) + " (keyframes must be sorted by increasing 't')");

  if (!k.contains("position")) r.fail("missing 'position'");
  key.pose.position = r.vec3(k["position"], "position");

  const bool hasTarget = k.contains("target"), hasForward = k.contains("forward");
  if (hasTarget == hasForward) r.fail("needs exactly one of 'target' and 'forward'");
  glm::vec3 forward;
  if (hasTarget) {
    forward = r.vec3(k["target"], "target") - key.pose.position;
    if (!(glm::length(forward) > 0.0f)) r.fail("'target' equals 'position'");
  } else {
    forward = r.nonZeroVec3(k["forward"], "forward");
  }
  const glm::vec3 up = k.contains("up") ? r.nonZeroVec3(k["up"], "up") : glm::vec3(0, 1, 0);
  std::optional<glm::quat> orientation = lookAlong(forward, up);
  if (!orientation) r.fail("'up' is parallel to the view direction (roll is undefined)");
  key.pose.orientation = *orientation;

  if (k.contains("yfov_deg")) {
    const float degrees = r.finiteFloat(k["yfov_deg"], "yfov_deg");
    if (!(degrees > 0.0f && degrees < 180.0f)) r.fail("'yfov_deg' must be in (0, 180)");
    key.pose.yfov = glm::radians(degrees);
  } else if (previous) {
    key.pose.yfov = previous->pose.yfov;
  } else {
    r.fail("missing 'yfov_deg' (the first keyframe must set the field of view)");
  }
  return key;
}

void readLightKeyframes(Reader r, const Json& lights,
                        std::map<uint32_t, std::vector<LightKeyframe>>& tracks) {
  if (!lights.is_array()) r.fail("'lights' must be an array");
  std::map<uint32_t, size_t> firstIndex;  // light -> index of its first keyframe in the file
  for (size_t i = 0; i < lights.size(); ++i) {
    const Json& k = lights[i];
    r.where = "light keyframe " + std::to_string(i);
    if (!k.is_object()) r.fail("must be an object");
    r.onlyKeys(k, {"t", "light", "position", "direction", "intensity"});
    if (!k.contains("light") || !k["light"].is_number_unsigned() || k["light"].get<uint64_t>() > UINT32_MAX)
      r.fail("'light' must be the scene's light index (an integer >= 0)");
    const uint32_t light = k["light"].get<uint32_t>();
    r.where += " (light " + std::to_string(light) + ")";

    LightKeyframe key;
    key.time = r.time(k);
    if (k.contains("position")) key.pose.position = r.vec3(k["position"], "position");
    if (k.contains("direction"))
      key.pose.direction = glm::normalize(r.nonZeroVec3(k["direction"], "direction"));
    if (k.contains("intensity")) {
      key.pose.intensity = r.finiteFloat(k["intensity"], "intensity");
      if (*key.pose.intensity < 0.0f) r.fail("'intensity' must not be negative");
    }
    if (!key.pose.position && !key.pose.direction && !key.pose.intensity)
      r.fail("sets none of 'position', 'direction', 'intensity'");

    std::vector<LightKeyframe>& track = tracks[light];
    if (!track.empty()) {
      const LightPose& first = track.front().pose;
      if (describeFields(first) != describeFields(key.pose))
        r.fail("sets " + describeFields(key.pose) + " but light " + std::to_string(light) +
               "'s first keyframe (light keyframe " + std::to_string(firstIndex[light]) +
               ") sets " + describeFields(first) + "; all keyframes of a light set the same fields");
      if (!(key.time > track.back().time))
        r.fail("time " + number(key.time) + " is not after light " +
               std::to_string(light) + "'s previous keyframe at " +
               number(track.back().time) + " (sort each light's keyframes by 't')");
    } else {
      firstIndex[light] = i;
    }
    track.push_back(key);
  }
}

}  // namespace

CameraPath parseCameraPath(std::string_view text, std::string_view sourceName) {
  Reader r{"camera path '" + std::string(sourceName) + "'", ""};
  Json doc;
  try {
    doc = Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {
    r.fail(std::string("malformed JSON: ") + e.what());
  }
  if (!doc.is_object()) r.fail("expected a JSON object with a \"keyframes\" array");
  r.onlyKeys(doc, {"keyframes", "lights", "description"});
  if (!doc.contains("keyframes") || !doc["keyframes"].is_array())
    r.fail("missing the \"keyframes\" array");
  const Json& keys = doc["keyframes"];
  if (keys.empty()) r.fail("\"keyframes\" is empty (a path needs at least one keyframe)");

  std::vector<CameraKeyframe> keyframes;
  for (size_t i = 0; i < keys.size(); ++i) {
    r.where = "keyframe " + std::to_string(i);
    keyframes.push_back(readKeyframe(r, keys[i], i ? &keyframes.back() : nullptr));
  }
  std::map<uint32_t, std::vector<LightKeyframe>> lights;
  if (doc.contains("lights")) {
    r.where = "";
    readLightKeyframes(r, doc["lights"], lights);
  }
  return CameraPath(std::move(keyframes), std::move(lights));
}

CameraPath loadCameraPath(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error("cannot open camera path '" + path.string() + "': it is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error("cannot open camera path '" + path.string() + "': " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error("cannot read camera path '" + path.string() + "'");
  return parseCameraPath(text.str(), path.string());
}

}  // namespace bounce::camera
