// The generated corridors (content/corridor-N.gltf, written by content/make_corridor.py; docs/corridor.md):
// N rooms of 4 x 3 x 4 m in a row along +X joined by doors through 0.2 m walls, a ceiling
// light in every room but rooms 2, 5, 8, ..., which are lit only through their doors. Checked
// from the loaded geometry: counts, lights, bounds, a closed inward-facing surface, rays that
// leave a room only through its doors, the camera and the walk path, and that the script
// writes the committed files byte for byte.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "engine/camera/camera_path_file.h"
#include "engine/error.h"
#include "engine/scene/scene.h"
#include "tests/unit/scene_fixture.h"

using namespace bounce;
namespace fs = std::filesystem;

namespace {

// The design (docs/corridor.md), restated here rather than read from the files.
constexpr float kLength = 4, kHeight = 3, kWidth = 4, kWall = 0.2f;
constexpr float kDoorZ0 = 1.5f, kDoorZ1 = 2.5f, kDoorHeight = 2.1f;
constexpr float kLightSize = 1, kLightDrop = 0.003f, kRadiance = 8;

bool isDark(int room) { return room % 3 == 2; }
float roomStart(int room) { return float(room) * (kLength + kWall); }
int litRooms(int rooms) {
  int lit = 0;
  for (int r = 0; r < rooms; ++r) lit += !isDark(r);
  return lit;
}

fs::path corridorPath(int rooms) { return fs::path(BOUNCE_CONTENT_DIR) / ("corridor-" + std::to_string(rooms) + ".gltf"); }

const scene::Scene& corridor(int rooms) {
  static std::map<int, std::unique_ptr<scene::Scene>> cache;
  auto& s = cache[rooms];
  if (!s) s = std::make_unique<scene::Scene>(scene::loadScene(corridorPath(rooms)));
  return *s;
}

struct Triangle {
  glm::dvec3 p[3];
  glm::dvec3 normal() const { return glm::normalize(glm::cross(p[1] - p[0], p[2] - p[0])); }
  double area() const { return 0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0])); }
  glm::dvec3 centroid() const { return (p[0] + p[1] + p[2]) / 3.0; }
};

Triangle triangleAt(const scene::Scene& s, uint32_t firstIndex) {
  Triangle t;
  for (int k = 0; k < 3; ++k) t.p[k] = glm::dvec3(s.vertices[s.indices[firstIndex + k]].position);
  return t;
}

// The triangles of the primitives whose name starts with `prefix` ("room3/", "light3/"), or
// of every primitive that is not an area light's emitter when the prefix is empty.
std::vector<Triangle> triangles(const scene::Scene& s, const std::string& prefix = "") {
  std::vector<Triangle> out;
  for (const scene::Primitive& p : s.primitives) {
    if (prefix.empty() ? p.areaLight : p.name.rfind(prefix, 0) != 0) continue;
    for (uint32_t i = p.firstIndex; i < p.firstIndex + p.indexCount; i += 3) out.push_back(triangleAt(s, i));
  }
  return out;
}

// Triangles of room `room`'s mesh: floor 3 strips, ceiling, 2 side walls (2 each), the two cross
// walls (4 without a door, 6 with one) and, east of every room but the last, the door's
// passage (floor, two jambs, lintel: 8).
size_t expectedRoomTriangles(int room, int rooms) {
  const bool west = room > 0, east = room + 1 < rooms;
  return 6 + 2 + 4 + (west ? 6 : 4) + (east ? 6 + 8 : 4);
}

class Corridor : public ::testing::TestWithParam<int> {
 protected:
  int rooms() const { return GetParam(); }
  const scene::Scene& s() const { return corridor(rooms()); }
};

TEST_P(Corridor, LoadsWithoutWarnings) {
  EXPECT_TRUE(s().warnings.empty()) << s().warnings.front();
  EXPECT_EQ(s().droppedDegenerateTriangles, 0u);
  EXPECT_EQ(scene::hashScene(s()), scene::hashScene(scene::loadScene(corridorPath(rooms()))));
}

TEST_P(Corridor, EveryRoomHasItsTrianglesAndArea) {
  size_t total = 0;
  for (int r = 0; r < rooms(); ++r) {
    const std::vector<Triangle> tris = triangles(s(), "room" + std::to_string(r) + "/");
    EXPECT_EQ(tris.size(), expectedRoomTriangles(r, rooms())) << "room " << r;
    double area = 0;
    for (const Triangle& t : tris) {
      area += t.area();
      for (const glm::dvec3& p : t.p) {
        ASSERT_GE(p.x, roomStart(r) - 1e-4) << "room " << r;
        ASSERT_LE(p.x, roomStart(r) + kLength + (r + 1 < rooms() ? kWall : 0) + 1e-4) << "room " << r;
      }
    }
    // Floor, ceiling, side walls; a cross wall is 12 m^2, 9.9 with its door; a passage 1.24.
    const double expected = 2 * 16 + 2 * 12 + (r > 0 ? 9.9 : 12) + (r + 1 < rooms() ? 9.9 + 1.24 : 12);
    EXPECT_NEAR(area, expected, 2e-5 * expected) << "room " << r;  // float coordinates up to 270 m
    total += tris.size();
  }
  const size_t lights = size_t(litRooms(rooms()));
  EXPECT_EQ(s().triangleCount(), total + 2 * lights) << "rooms' triangles and two per light, nothing else";
}

TEST_P(Corridor, LitRoomsHaveACeilingAreaLightAndDarkRoomsNone) {
  ASSERT_EQ(s().lights.size(), size_t(litRooms(rooms())));
  size_t emitters = 0;
  for (const scene::Primitive& p : s().primitives) emitters += p.areaLight;
  EXPECT_EQ(emitters, s().lights.size()) << "one emitter primitive per area light";
  size_t next = 0;
  for (int r = 0; r < rooms(); ++r) {
    const std::string name = "light" + std::to_string(r) + "/";
    const std::vector<Triangle> quad = triangles(s(), name);
    if (isDark(r)) {
      EXPECT_TRUE(quad.empty()) << "dark room " << r << " has a light";
      continue;
    }
    ASSERT_EQ(quad.size(), 2u) << "room " << r;
    for (const Triangle& t : quad) EXPECT_NEAR(glm::distance(t.normal(), glm::dvec3(0, -1, 0)), 0.0, 1e-6) << r;
    const scene::Light& l = s().lights.at(next++);  // in room order
    EXPECT_EQ(l.type, scene::LightType::Area) << r;
    const glm::vec3 centre(roomStart(r) + 0.5f * kLength, kHeight - kLightDrop, 0.5f * kWidth);
    EXPECT_LE(glm::distance(l.position, centre), 1e-4f) << "room " << r;
    EXPECT_LE(glm::distance(l.direction, glm::vec3(0, -1, 0)), 1e-6f) << r;
    EXPECT_NEAR(l.area(), kLightSize * kLightSize, 1e-5f) << r;
    EXPECT_LE(glm::distance(l.color * l.intensity, glm::vec3(kRadiance)), 1e-4f) << r;
  }
}

TEST_P(Corridor, DiffuseColouredMaterialsWithAlbedoAtMostPointEight) {
  std::set<std::array<float, 3>> colours;
  for (const scene::Primitive& p : s().primitives) {
    const scene::Material& m = s().materials.at(p.material);
    EXPECT_LE(std::max({m.meanAlbedo.r, m.meanAlbedo.g, m.meanAlbedo.b}), 0.8f) << m.name;
    if (!p.areaLight) {
      EXPECT_EQ(m.emissive, glm::vec3(0)) << m.name << " emits";
    }
    colours.insert({m.meanAlbedo.r, m.meanAlbedo.g, m.meanAlbedo.b});
  }
  EXPECT_GE(colours.size(), 6u) << "white, floor, light and side walls of several colours";
}

TEST_P(Corridor, BoundsGrowLinearlyWithTheRooms) {
  const scene::Bounds& b = s().bounds;
  EXPECT_LE(glm::distance(b.min, glm::vec3(0)), 1e-5f);
  EXPECT_NEAR(b.max.x, float(rooms()) * (kLength + kWall) - kWall, 1e-4f);
  EXPECT_NEAR(b.max.y, kHeight, 1e-6f);
  EXPECT_NEAR(b.max.z, kWidth, 1e-6f);
}

// Vertices welded by position (the generator writes shared corners bit for bit).
struct Welded {
  std::vector<std::array<uint32_t, 3>> triangles;
  size_t vertexCount = 0;
};

Welded weld(const std::vector<Triangle>& tris) {
  std::map<std::array<double, 3>, uint32_t> ids;
  Welded w;
  for (const Triangle& t : tris) {
    std::array<uint32_t, 3> tri{};
    for (int k = 0; k < 3; ++k) tri[k] = ids.emplace(std::array<double, 3>{t.p[k].x, t.p[k].y, t.p[k].z}, uint32_t(ids.size())).first->second;
    w.triangles.push_back(tri);
  }
  w.vertexCount = ids.size();
  return w;
}

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

TEST_P(Corridor, SurfaceIsClosedConnectedAndFacesIntoTheRooms) {
  const std::vector<Triangle> tris = triangles(s());
  const Welded w = weld(tris);
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const auto& t : w.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  size_t unmatched = 0;
  for (const auto& [edge, count] : directed) {
    auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) ++unmatched;
  }
  EXPECT_EQ(unmatched, 0u) << "every edge is shared by two triangles wound against each other (no hole, no crack)";
  // One piece: triangles joined through shared edges.
  std::vector<uint32_t> parent(w.triangles.size());
  std::iota(parent.begin(), parent.end(), 0u);
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> owner;
  for (uint32_t i = 0; i < w.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = w.triangles[i][k], b = w.triangles[i][(k + 1) % 3];
      auto [it, fresh] = owner.emplace(std::minmax(a, b), i);
      if (!fresh) parent[findRoot(parent, i)] = findRoot(parent, it->second);
    }
  std::set<uint32_t> pieces;
  for (uint32_t i = 0; i < parent.size(); ++i) pieces.insert(findRoot(parent, i));
  EXPECT_EQ(pieces.size(), 1u) << "the rooms are joined by their doors";
  // A sphere: V - E + F = 2.
  EXPECT_EQ(int64_t(w.vertexCount) - int64_t(directed.size() / 2) + int64_t(w.triangles.size()), 2);
  // Divergence theorem: the enclosed volume, negative because the faces point inwards.
  double volume = 0;
  for (const Triangle& t : tris) volume += glm::dot(t.p[0], glm::cross(t.p[1], t.p[2])) / 6.0;
  const double air = rooms() * double(kLength * kHeight * kWidth) +
                     (rooms() - 1) * double(kWall) * double(kDoorZ1 - kDoorZ0) * double(kDoorHeight);
  EXPECT_NEAR(volume, -air, 1e-6 * air);
}

// Nearest hit of a ray with a triangle (Moller-Trumbore), or a negative distance.
double intersect(const glm::dvec3& o, const glm::dvec3& d, const Triangle& t) {
  const glm::dvec3 e1 = t.p[1] - t.p[0], e2 = t.p[2] - t.p[0], q = glm::cross(d, e2);
  const double det = glm::dot(e1, q);
  if (std::abs(det) < 1e-12) return -1;
  const glm::dvec3 s = o - t.p[0];
  const double u = glm::dot(s, q) / det;
  const glm::dvec3 r = glm::cross(s, e1);
  const double v = glm::dot(d, r) / det;
  if (u < 0 || v < 0 || u + v > 1) return -1;
  return glm::dot(e2, r) / det;
}

struct Hit {
  double distance = -1;
  const Triangle* triangle = nullptr;
};

Hit firstHit(const std::vector<Triangle>& tris, const glm::dvec3& o, const glm::dvec3& d) {
  Hit best;
  for (const Triangle& t : tris) {
    const double h = intersect(o, d, t);
    if (h > 1e-9 && (best.distance < 0 || h < best.distance)) best = {h, &t};
  }
  return best;
}

bool inDoor(double y, double z) { return y >= 0 && y <= kDoorHeight && z >= kDoorZ0 && z <= kDoorZ1; }

// Rays in every direction from inside each room: each hits the front of a surface (light
// never reaches the back of one, so none leaks through a wall), and a ray that ends outside
// the room left it through a door.
TEST_P(Corridor, RaysLeaveARoomOnlyThroughItsDoors) {
  const std::vector<Triangle> tris = triangles(s());
  constexpr int kDirections = 96;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const glm::dvec3 offsets[] = {{2.0, 1.5, 2.0}, {0.7, 0.4, 3.1}, {3.6, 2.6, 0.5}};
  size_t throughDoors = 0;
  for (int r = 0; r < rooms(); ++r) {
    const double x0 = roomStart(r), x1 = x0 + kLength;
    for (const glm::dvec3& offset : offsets)
      for (int k = 0; k < kDirections; ++k) {
        const double y = 1.0 - 2.0 * (k + 0.5) / kDirections, ring = std::sqrt(1.0 - y * y);
        const glm::dvec3 d(ring * std::cos(golden * k), y, ring * std::sin(golden * k));
        const glm::dvec3 o = glm::dvec3(x0, 0, 0) + offset;
        const Hit hit = firstHit(tris, o, d);
        ASSERT_GT(hit.distance, 0) << "room " << r << ": a ray escaped the corridor";
        ASSERT_LT(glm::dot(hit.triangle->normal(), d), 0) << "room " << r << ": a ray hit the back of a surface";
        const glm::dvec3 p = o + hit.distance * d;
        if (p.x >= x0 - 1e-4 && p.x <= x1 + 1e-4) continue;
        const double wall = p.x < x0 ? x0 : x1;
        const glm::dvec3 crossing = o + ((wall - o.x) / d.x) * d;
        EXPECT_TRUE(inDoor(crossing.y, crossing.z))
            << "room " << r << ": a ray left through the wall at y " << crossing.y << ", z " << crossing.z;
        ++throughDoors;
      }
  }
  EXPECT_GT(throughDoors, 0u) << "no ray found a door";
}

// A dark room is lit through its doors: part of its floor sees a neighbour's light directly.
TEST_P(Corridor, DarkRoomsSeeANeighboursLightThroughADoor) {
  const std::vector<Triangle> tris = triangles(s());
  for (int r = 2; r < rooms(); r += 3) {
    ASSERT_TRUE(isDark(r));
    const glm::dvec3 floorPoint(roomStart(r) + 0.8, 1e-3, 0.5 * kWidth);  // just inside the west door
    const glm::dvec3 light(roomStart(r - 1) + 0.5 * kLength, kHeight - kLightDrop - 1e-3, 0.5 * kWidth);
    const glm::dvec3 d = glm::normalize(light - floorPoint);
    const Hit hit = firstHit(tris, floorPoint, d);
    EXPECT_TRUE(hit.distance < 0 || hit.distance > glm::distance(light, floorPoint))
        << "dark room " << r << ": the floor by the door does not see room " << r - 1 << "'s light";
  }
}

TEST_P(Corridor, CameraInRoomZeroLooksDownTheCorridor) {
  ASSERT_EQ(s().cameras.size(), 1u);
  const scene::Camera& c = s().cameras[0];
  EXPECT_LE(glm::distance(c.position, glm::vec3(0.4f, 1.6f, 2.0f)), 1e-6f);
  EXPECT_LE(glm::distance(c.forward, glm::vec3(1, 0, 0)), 1e-6f);
  EXPECT_LE(glm::distance(c.up, glm::vec3(0, 1, 0)), 1e-6f);
  EXPECT_NEAR(c.yfov, glm::radians(55.0f), 1e-6f);
  EXPECT_EQ(c.aspect, 0.0f) << "the viewport's aspect";
}

INSTANTIATE_TEST_SUITE_P(Rooms, Corridor, ::testing::Values(4, 16, 64),
                         [](const ::testing::TestParamInfo<int>& info) { return std::to_string(info.param); });

// A lower bound of how far `p` is inside the air of the first four rooms and their doors
// (negative: in a wall): the distance to the walls of a room, or of a door's opening
// extended 0.5 m into the rooms on both sides.
double clearance(const glm::dvec3& p) {
  double best = -1e9;
  for (int r = 0; r < 4; ++r) {
    const double x0 = roomStart(r), x1 = x0 + kLength;
    best = std::max(best, std::min({p.x - x0, x1 - p.x, p.y, kHeight - p.y, p.z, kWidth - p.z}));
    if (r < 3 && p.x >= x1 - 0.5 && p.x <= roomStart(r + 1) + 0.5)
      best = std::max(best, std::min({p.y, kDoorHeight - p.y, p.z - kDoorZ0, kDoorZ1 - p.z}));
  }
  return best;
}

TEST(CorridorWalk, WalksThroughTheDoorsOfTheFirstFourRoomsAtWalkingSpeed) {
  const camera::CameraPath path = camera::loadCameraPath(BOUNCE_CONTENT_DIR "/camera-paths/corridor-walk.json");
  const scene::Camera& c = corridor(4).cameras.at(0);
  const camera::CameraPose start = path.evaluate(path.startTime());
  EXPECT_LE(glm::distance(start.position, c.position), 1e-6f) << "starts at the scene's camera";
  EXPECT_LE(glm::distance(start.forward(), c.forward), 1e-6f);
  double maxSpeed = 0, walked = 0, minClearance = 1e9;
  glm::dvec3 previous(start.position);
  std::set<int> visited;
  constexpr double kStep = 1.0 / 120.0;
  for (double t = path.startTime() + kStep; t <= path.endTime() + 1e-9; t += kStep) {
    const glm::dvec3 p(path.evaluate(t).position);
    maxSpeed = std::max(maxSpeed, glm::distance(p, previous) / kStep);
    walked += glm::distance(p, previous);
    minClearance = std::min(minClearance, clearance(p));
    visited.insert(int(std::floor(p.x / (kLength + kWall))));
    previous = p;
  }
  EXPECT_GE(minClearance, 0.3) << "the eye stays 30 cm or more from every wall, jamb and lintel";
  EXPECT_EQ(visited, (std::set<int>{0, 1, 2, 3})) << "rooms 0 to 3, which every corridor has";
  EXPECT_LE(maxSpeed, 1.4 * 1.05) << "walking speed, 1.4 m/s";
  EXPECT_NEAR(walked, 14.0, 1e-3) << "from x = 0.4 to 14.4 along the middle";
  const camera::CameraPose end = path.evaluate(path.endTime());
  EXPECT_LE(glm::distance(end.forward(), glm::vec3(-1, 0, 0)), 1e-5f) << "ends looking back into room 2";
}

// Runs a shell command; its exit status and what it printed (stdout and stderr).
std::pair<int, std::string> run(const std::string& command) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  char buffer[4096];
  while (size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

bool havePython() { return std::system("python3 -c 'import sys; sys.exit(sys.version_info < (3, 6))' >/dev/null 2>&1") == 0; }

std::string script() { return std::string("python3 '") + BOUNCE_CONTENT_DIR + "/make_corridor.py'"; }

using scene_test::readBytes;
using scene_test::TempDir;

TEST(CorridorScript, CommittedFilesAreTheScriptsOutput) {
  if (!havePython()) GTEST_SKIP() << "python3 (3.6 or later) not found: the generator is not checked";
  const auto [status, output] = run(script() + " --check");
  EXPECT_EQ(status, 0) << output;
  // Twice into a fresh folder: the same bytes both times, and the same as the committed files.
  TempDir dir;
  for (int pass = 0; pass < 2; ++pass) {
    const auto [written, log] = run(script() + " 4 16 64 --out '" + dir.path.string() + "'");
    ASSERT_EQ(written, 0) << log;
    for (int rooms : {4, 16, 64}) {
      const std::string name = "corridor-" + std::to_string(rooms) + ".gltf";
      EXPECT_TRUE(readBytes(dir.path / name) == readBytes(corridorPath(rooms))) << name << ", pass " << pass;
    }
  }
}

TEST(CorridorScript, CheckNamesAFileThatDiffers) {
  if (!havePython()) GTEST_SKIP() << "python3 (3.6 or later) not found: the generator is not checked";
  TempDir dir;
  ASSERT_EQ(run(script() + " 4 --out '" + dir.path.string() + "'").first, 0);
  std::ofstream(dir.path / "corridor-4.gltf", std::ios::app) << " ";
  const auto [status, output] = run(script() + " 4 --check --out '" + dir.path.string() + "'");
  EXPECT_EQ(status, 1);
  EXPECT_NE(output.find("corridor-4.gltf: differs"), std::string::npos) << output;
  const auto [missing, why] = run(script() + " 16 --check --out '" + dir.path.string() + "'");
  EXPECT_EQ(missing, 1);
  EXPECT_NE(why.find("corridor-16.gltf: cannot read"), std::string::npos) << why;
}

TEST(CorridorScript, PlainEmittersAreTheSameSceneWithoutAreaLights) {
  if (!havePython()) GTEST_SKIP() << "python3 (3.6 or later) not found: the generator is not checked";
  TempDir dir;
  const auto [status, output] = run(script() + " 16 --plain-emitters --out '" + dir.path.string() + "'");
  ASSERT_EQ(status, 0) << output;
  const scene::Scene plain = scene::loadScene(dir.path / "corridor-16-plain.gltf");
  const scene::Scene& area = corridor(16);
  EXPECT_TRUE(plain.lights.empty()) << "no analytic lights";
  ASSERT_EQ(plain.triangleCount(), area.triangleCount());
  ASSERT_EQ(plain.primitives.size(), area.primitives.size());
  for (size_t i = 0; i < plain.primitives.size(); ++i) {
    EXPECT_FALSE(plain.primitives[i].areaLight) << plain.primitives[i].name;
    EXPECT_EQ(plain.materials.at(plain.primitives[i].material).emissive,
              area.materials.at(area.primitives[i].material).emissive) << plain.primitives[i].name << " emits as before";
  }
  for (size_t i = 0; i < plain.indices.size(); ++i)
    ASSERT_EQ(plain.vertices[plain.indices[i]].position, area.vertices[area.indices[i]].position) << "index " << i;
}

TEST(CorridorScript, BadArgumentsAreNamed) {
  if (!havePython()) GTEST_SKIP() << "python3 (3.6 or later) not found: the generator is not checked";
  TempDir dir;
  const std::string out = " --out '" + dir.path.string() + "'";
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {" 0", "room count 0 is not in 1..1024"},
           {" 5000", "room count 5000 is not in 1..1024"},
           {" four", "room count 'four' is not an integer"}}) {
    const auto [status, output] = run(script() + args + out);
    EXPECT_EQ(status, 2) << args;
    EXPECT_NE(output.find(message), std::string::npos) << args << ": " << output;
  }
  const auto [status, output] = run(script() + " 4 --out '" + (dir.path / "none").string() + "'");
  EXPECT_EQ(status, 2);
  EXPECT_NE(output.find("none: no such folder"), std::string::npos) << output;
  EXPECT_TRUE(fs::is_empty(dir.path)) << "nothing written on bad input";
}

}  // namespace
