// Camera path files: the documented example and shipped paths load and stay in their
// scenes; every kind of bad input throws bounce::Error naming the file, element and key.
#include <gtest/gtest.h>

#include <fstream>
#include <initializer_list>
#include <sstream>

#include "engine/camera/camera_path_file.h"
#include "engine/error.h"

using namespace bounce::camera;

namespace {

const std::string kContent = BOUNCE_CONTENT_DIR "/camera-paths/";

// Expects parsing to fail with a message containing every fragment.
void expectError(const std::string& json, std::initializer_list<std::string> fragments) {
  try {
    parseCameraPath(json, "test.json");
    ADD_FAILURE() << "no error for: " << json;
  } catch (const bounce::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("test.json"), std::string::npos) << message;
    for (const std::string& f : fragments)
      EXPECT_NE(message.find(f), std::string::npos) << "'" << f << "' not in: " << message;
  }
}

// A keyframe array with one bad entry (index 2) among good ones.
std::string withKeyframe2(const std::string& bad) {
  return R"({"keyframes": [
    {"t": 0, "position": [0, 0, 0], "forward": [0, 0, -1], "yfov_deg": 40},
    {"t": 1, "position": [1, 0, 0], "forward": [0, 0, -1]},
    )" + bad + R"(,
    {"t": 9, "position": [3, 0, 0], "forward": [0, 0, -1]}]})";
}

std::string withLights(const std::string& lights) {
  return R"({"keyframes": [{"t": 0, "position": [0, 0, 0], "forward": [0, 0, -1], "yfov_deg": 40}],
             "lights": [)" + lights + "]}";
}

std::string readmeExample() {
  std::ifstream in(kContent + "README.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const size_t begin = s.find("```json\n");
  const size_t end = s.find("```", begin + 8);
  if (begin == std::string::npos || end == std::string::npos) return "";
  return s.substr(begin + 8, end - begin - 8);
}

}  // namespace

TEST(CameraPathFile, ReadmeExampleParses) {
  const std::string example = readmeExample();
  ASSERT_FALSE(example.empty()) << "no ```json block in the README";
  CameraPath path = parseCameraPath(example, "README.md");
  ASSERT_EQ(path.keyframes().size(), 3u);
  // Keyframe 1 has no yfov_deg: it keeps keyframe 0's.
  EXPECT_FLOAT_EQ(path.keyframes()[1].pose.yfov, glm::radians(39.3077f));
  EXPECT_FLOAT_EQ(path.keyframes()[2].pose.yfov, glm::radians(50.0f));
  // 'target' turns into a forward direction towards it.
  const CameraPose& k1 = path.keyframes()[1].pose;
  EXPECT_NEAR(glm::distance(k1.forward(), glm::normalize(glm::vec3(278, 274, 280) - k1.position)),
              0.0f, 1e-6f);
  EXPECT_EQ(path.lightIndices(), (std::vector<uint32_t>{0, 1}));
  EXPECT_FLOAT_EQ(*path.evaluateLight(0, 2.0)->intensity, 0.625f);
  EXPECT_FALSE(path.evaluateLight(1, 2.0)->position.has_value());
  EXPECT_NEAR(glm::length(*path.evaluateLight(1, 2.0)->direction), 1.0f, 1e-6f);
}

TEST(CameraPathFile, CornellOrbitStartsAtThePublishedCameraAndStaysInView) {
  CameraPath path = loadCameraPath(kContent + "cornell-orbit.json");
  CameraPose start = path.evaluate(path.startTime());
  EXPECT_EQ(start.position, glm::vec3(278, 273, -800));
  EXPECT_NEAR(glm::distance(start.forward(), glm::vec3(0, 0, 1)), 0.0f, 1e-6f);
  EXPECT_NEAR(start.yfov, glm::radians(39.3077f), 1e-6f);
  // Loops: ends where it started.
  EXPECT_NEAR(glm::distance(path.evaluate(path.endTime()).position, start.position), 0.0f, 1e-4f);
  // Never outside the box's walls, floor or ceiling (x 0..556, y 0..548.8), and never
  // through the back wall (z 559.2); in front of the opening (z < 0) is fine.
  bool wentInside = false;
  for (uint64_t f = 0; f < 500; ++f) {
    CameraPose p = path.evaluateAtFrame(f, 500);
    ASSERT_GT(p.position.x, 20.0f) << f;
    ASSERT_LT(p.position.x, 536.0f) << f;
    ASSERT_GT(p.position.y, 20.0f) << f;
    ASSERT_LT(p.position.y, 528.0f) << f;
    ASSERT_LT(p.position.z, 500.0f) << f;
    ASSERT_GT(p.forward().z, 0.0f) << f;  // always looking into the box
    wentInside = wentInside || p.position.z > 0.0f;
  }
  EXPECT_TRUE(wentInside);
}

TEST(CameraPathFile, SponzaWalkStaysInTheAtriumAtEyeHeight) {
  CameraPath path = loadCameraPath(kContent + "sponza-walk.json");
  CameraPose start = path.evaluate(path.startTime());
  EXPECT_EQ(start.position, glm::vec3(1150, 160, -40));
  EXPECT_NEAR(glm::distance(start.forward(),
                            glm::normalize(glm::vec3(-1000, 420, 0) - start.position)), 0.0f, 1e-6f);
  const glm::vec3 lo(-1920.9f, -126.4f, -1182.8f), hi(1799.9f, 1429.4f, 1105.4f);
  for (uint64_t f = 0; f < 500; ++f) {
    glm::vec3 p = path.evaluateAtFrame(f, 500).position;
    ASSERT_TRUE(glm::all(glm::greaterThan(p, lo)) && glm::all(glm::lessThan(p, hi))) << f;
    ASSERT_GE(p.y, 150.0f) << f;
    ASSERT_LE(p.y, 310.0f) << f;
    ASSERT_LT(std::abs(p.z + 20.0f), 250.0f) << f;  // near the atrium's long axis
  }
}

TEST(CameraPathFile, MissingFileNamesThePath) {
  try {
    loadCameraPath("/nonexistent/bounce/walk.json");
    FAIL() << "no error";
  } catch (const bounce::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/bounce/walk.json"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(loadCameraPath(kContent), bounce::Error);  // a directory
}

TEST(CameraPathFile, MalformedJson) {
  expectError(R"({"keyframes": [{"t": 0,)", {"malformed JSON"});
  expectError(R"({"keyframes": [{"t": NaN}]})", {"malformed JSON", "line 1"});
  expectError("[1, 2]", {"\"keyframes\""});
  expectError(R"({"keyframes": []})", {"at least one keyframe"});
  expectError(R"({"keyframes": 3})", {"\"keyframes\""});
  expectError(R"({"keyframe": []})", {"unknown key 'keyframe'"});
}

TEST(CameraPathFile, KeyframesMustBeSortedByTime) {
  expectError(withKeyframe2(R"({"t": 0.5, "position": [2, 0, 0], "forward": [0, 0, -1]})"),
              {"keyframe 2", "sorted"});
  expectError(withKeyframe2(R"({"t": 1, "position": [2, 0, 0], "forward": [0, 0, -1]})"),
              {"keyframe 2", "not after"});
}

TEST(CameraPathFile, NumbersMustBeFinite) {
  // JSON has no NaN; values beyond float range become infinite and are refused.
  expectError(withKeyframe2(R"({"t": 2, "position": [1e300, 0, 0], "forward": [0, 0, -1]})"),
              {"keyframe 2", "'position'", "finite"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, "x", 0], "forward": [0, 0, -1]})"),
              {"keyframe 2", "'position'", "number"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0], "forward": [0, 0, -1]})"),
              {"keyframe 2", "'position'", "[x, y, z]"});
  expectError(withKeyframe2(R"({"t": "2", "position": [0, 0, 0], "forward": [0, 0, -1]})"),
              {"keyframe 2", "'t'"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0, 0], "forward": [0, 0, -1], "yfov_deg": 1e300})"),
              {"keyframe 2", "'yfov_deg'", "finite"});
}

TEST(CameraPathFile, BadOrientations) {
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0, 0], "forward": [0, 0, -1], "up": [0, 0, 0]})"),
              {"keyframe 2", "'up'", "zero length"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0, 0], "forward": [0, 0, 0]})"),
              {"keyframe 2", "'forward'", "zero length"});
  expectError(withKeyframe2(R"({"t": 2, "position": [1, 2, 3], "target": [1, 2, 3]})"),
              {"keyframe 2", "'target' equals 'position'"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0, 0], "forward": [0, -5, 0]})"),
              {"keyframe 2", "parallel"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0, 0]})"),
              {"keyframe 2", "'target'", "'forward'"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0, 0], "forward": [0, 0, 1], "target": [0, 0, 1]})"),
              {"keyframe 2", "exactly one"});
  expectError(withKeyframe2(R"({"t": 2, "forward": [0, 0, 1]})"), {"keyframe 2", "'position'"});
}

TEST(CameraPathFile, FieldOfViewRules) {
  expectError(R"({"keyframes": [{"t": 0, "position": [0, 0, 0], "forward": [0, 0, -1]}]})",
              {"keyframe 0", "'yfov_deg'"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0, 0], "forward": [0, 0, -1], "yfov_deg": 180})"),
              {"keyframe 2", "'yfov_deg'", "(0, 180)"});
  expectError(withKeyframe2(R"({"t": 2, "position": [0, 0, 0], "forward": [0, 0, -1], "yfov_deg": -3})"),
              {"keyframe 2", "'yfov_deg'"});
}

TEST(CameraPathFile, UnknownKeysAreTypos) {
  expectError(withKeyframe2(R"({"t": 2, "postion": [0, 0, 0], "forward": [0, 0, -1]})"),
              {"keyframe 2", "unknown key 'postion'"});
  expectError(withKeyframe2("7"), {"keyframe 2", "object"});
  // "comment" is allowed anywhere.
  EXPECT_NO_THROW(parseCameraPath(
      withKeyframe2(R"({"t": 2, "position": [0, 0, 0], "forward": [0, 0, -1], "comment": "x"})"),
      "ok.json"));
}

TEST(CameraPathFile, BadLightKeyframes) {
  expectError(withLights(R"({"t": 0, "position": [0, 1, 0]})"), {"light keyframe 0", "'light'"});
  expectError(withLights(R"({"t": 0, "light": -1, "position": [0, 1, 0]})"),
              {"light keyframe 0", "'light'"});
  expectError(withLights(R"({"t": 0, "light": 0})"), {"light keyframe 0", "none of"});
  expectError(withLights(R"({"t": 0, "light": 0, "intensity": -1})"),
              {"light keyframe 0 (light 0)", "'intensity'", "negative"});
  expectError(withLights(R"({"t": 0, "light": 3, "direction": [0, 0, 0]})"),
              {"light keyframe 0 (light 3)", "'direction'", "zero length"});
  expectError(withLights(R"({"t": 0, "light": 0, "position": [0, 1, 0]},
                            {"t": 0, "light": 1, "position": [0, 1, 0], "intensity": 2},
                            {"t": 1, "light": 0, "position": [0, 1, 0], "intensity": 2})"),
              {"light keyframe 2 (light 0)", "light keyframe 0", "same fields"});
  expectError(withLights(R"({"t": 1, "light": 0, "intensity": 1},
                            {"t": 0, "light": 1, "intensity": 1},
                            {"t": 0.5, "light": 0, "intensity": 2})"),
              {"light keyframe 2 (light 0)", "not after"});
  expectError(withLights(R"({"t": 0, "light": 0, "intensity": 1, "colour": [1, 1, 1]})"),
              {"light keyframe 0", "unknown key 'colour'"});
  expectError(R"({"keyframes": [{"t": 0, "position": [0, 0, 0], "forward": [0, 0, -1], "yfov_deg": 40}],
                  "lights": {}})",
              {"'lights'", "array"});
}
