#pragma once
// Small glTF files written by the scene tests: a builder over nlohmann::json with one
// embedded (data URI) or external buffer, a temporary directory, and PNG encoding.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <stb_image_write.h>

#include <glm/glm.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace scene_test {

using json = nlohmann::json;
namespace fs = std::filesystem;

inline std::string base64(const std::vector<uint8_t>& data) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < data.size(); i += 3) {
    uint32_t v = uint32_t(data[i]) << 16;
    if (i + 1 < data.size()) v |= uint32_t(data[i + 1]) << 8;
    if (i + 2 < data.size()) v |= data[i + 2];
    out += digits[(v >> 18) & 63];
    out += digits[(v >> 12) & 63];
    out += i + 1 < data.size() ? digits[(v >> 6) & 63] : '=';
    out += i + 2 < data.size() ? digits[v & 63] : '=';
  }
  return out;
}

// A fresh directory under the system temp dir, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() / ("bounce-scene-" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path file(const std::string& name) const { return path / name; }
};

inline void writeBytes(const fs::path& p, const void* data, size_t size) {
  std::ofstream out(p, std::ios::binary);
  out.write(static_cast<const char*>(data), std::streamsize(size));
}
inline void writeText(const fs::path& p, const std::string& text) { writeBytes(p, text.data(), text.size()); }
inline std::vector<uint8_t> readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

// RGBA8 pixels -> PNG bytes.
inline std::vector<uint8_t> encodePng(int w, int h, const std::vector<uint8_t>& rgba) {
  std::vector<uint8_t> out;
  stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        auto* o = static_cast<std::vector<uint8_t>*>(ctx);
        o->insert(o->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
      },
      &out, w, h, 4, rgba.data(), w * 4);
  return out;
}

enum : int { kByte = 5120, kUByte = 5121, kShort = 5122, kUShort = 5123, kUInt = 5125, kFloat = 5126 };

struct GltfBuilder {
  json doc;
  std::vector<uint8_t> bin;

  GltfBuilder() {
    doc["asset"] = {{"version", "2.0"}};
    doc["scene"] = 0;
    doc["scenes"] = json::array({json{{"nodes", json::array()}}});
  }

  int push(const char* array, json item) {
    doc[array].push_back(std::move(item));
    return int(doc[array].size()) - 1;
  }

  int addView(const void* data, size_t size, int stride = 0) {
    while (bin.size() % 4) bin.push_back(0);
    json view = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
    if (stride) view["byteStride"] = stride;
    bin.insert(bin.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + size);
    return push("bufferViews", view);
  }
  int addAccessor(int view, int componentType, size_t count, const char* type, bool normalized = false,
                  size_t byteOffset = 0) {
    json a = {{"bufferView", view}, {"componentType", componentType}, {"count", count}, {"type", type}};
    if (normalized) a["normalized"] = true;
    if (byteOffset) a["byteOffset"] = byteOffset;
    return push("accessors", a);
  }
  int addVec3(const std::vector<glm::vec3>& v) {
    return addAccessor(addView(v.data(), v.size() * 12), kFloat, v.size(), "VEC3");
  }
  int addVec2(const std::vector<glm::vec2>& v) {
    return addAccessor(addView(v.data(), v.size() * 8), kFloat, v.size(), "VEC2");
  }
  int addIndices(const std::vector<uint32_t>& idx, int componentType = kUInt) {
    std::vector<uint8_t> bytes;
    size_t size = componentType == kUByte ? 1 : componentType == kUShort ? 2 : 4;
    for (uint32_t i : idx) {
      uint8_t b[4];
      std::memcpy(b, &i, 4);  // little-endian: the low bytes come first
      bytes.insert(bytes.end(), b, b + size);
    }
    return addAccessor(addView(bytes.data(), bytes.size()), componentType, idx.size(), "SCALAR");
  }
  // A mesh with one primitive; returns the mesh index.
  int addMesh(json primitive, const std::string& name = "") {
    json mesh = {{"primitives", json::array({std::move(primitive)})}};
    if (!name.empty()) mesh["name"] = name;
    return push("meshes", mesh);
  }
  // A node, listed as a root of scene 0 unless `root` is false.
  int addNode(json node, bool root = true) {
    int n = push("nodes", std::move(node));
    if (root) doc["scenes"][0]["nodes"].push_back(n);
    return n;
  }
  // Positions (+ optional indices) as one triangle primitive in a root node; returns the mesh.
  int addTriangles(const std::vector<glm::vec3>& positions, const std::vector<uint32_t>& indices = {},
                   json extra = json::object()) {
    json prim = {{"attributes", {{"POSITION", addVec3(positions)}}}};
    if (!indices.empty()) prim["indices"] = addIndices(indices);
    prim.update(extra);
    int mesh = addMesh(prim);
    addNode({{"mesh", mesh}});
    return mesh;
  }

  json finished(bool embedBuffer = true, const std::string& binUri = "buffer.bin") const {
    json d = doc;
    if (!bin.empty()) {
      json buffer = {{"byteLength", bin.size()}};
      buffer["uri"] = embedBuffer ? "data:application/octet-stream;base64," + base64(bin) : binUri;
      d["buffers"] = json::array({buffer});
    }
    return d;
  }
  std::string text() const { return finished().dump(); }

  // Writes <dir>/<name> with the buffer embedded; returns the path.
  fs::path write(const TempDir& dir, const std::string& name = "scene.gltf") const {
    fs::path p = dir.file(name);
    writeText(p, text());
    return p;
  }
  // Writes <name> and its buffer as the external file buffer.bin.
  fs::path writeExternal(const TempDir& dir, const std::string& name = "scene.gltf") const {
    writeBytes(dir.file("buffer.bin"), bin.data(), bin.size());
    fs::path p = dir.file(name);
    writeText(p, finished(false).dump());
    return p;
  }
  // Writes a GLB with the buffer as its BIN chunk.
  fs::path writeGlb(const TempDir& dir, const std::string& name = "scene.glb") const {
    json d = doc;
    std::vector<uint8_t> chunk = bin;
    while (chunk.size() % 4) chunk.push_back(0);
    if (!bin.empty()) d["buffers"] = json::array({json{{"byteLength", bin.size()}}});
    std::string js = d.dump();
    while (js.size() % 4) js += ' ';
    std::vector<uint8_t> out;
    auto u32 = [&out](uint32_t v) {
      uint8_t b[4];
      std::memcpy(b, &v, 4);
      out.insert(out.end(), b, b + 4);
    };
    uint32_t total = uint32_t(12 + 8 + js.size() + (chunk.empty() ? 0 : 8 + chunk.size()));
    out.insert(out.end(), {'g', 'l', 'T', 'F'});
    u32(2), u32(total), u32(uint32_t(js.size())), u32(0x4E4F534Au);
    out.insert(out.end(), js.begin(), js.end());
    if (!chunk.empty()) {
      u32(uint32_t(chunk.size())), u32(0x004E4942u);
      out.insert(out.end(), chunk.begin(), chunk.end());
    }
    fs::path p = dir.file(name);
    writeBytes(p, out.data(), out.size());
    return p;
  }
};

// One unit quad in the XY plane facing +Z (counter-clockwise), as two indexed triangles.
inline std::vector<glm::vec3> quadPositions() { return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}; }
inline std::vector<uint32_t> quadIndices() { return {0, 1, 2, 0, 2, 3}; }

// Runs `f`, expecting bounce::Error; returns its message ("" and a test failure otherwise).
template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const bounce::Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than bounce::Error: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no error thrown";
  return "";
}

// EXPECT_TRUE(contains(message, "part")) prints both on failure.
inline ::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

// `levels` nested JSON arrays.
inline json nestedArrays(int levels) {
  json j = json::array();
  for (int i = 1; i < levels; ++i) j = json::array({j});
  return j;
}

inline bool anyWarningHas(const std::vector<std::string>& warnings, const std::string& a,
                          const std::string& b = "", const std::string& c = "") {
  for (const auto& w : warnings)
    if (w.find(a) != std::string::npos && w.find(b) != std::string::npos && w.find(c) != std::string::npos)
      return true;
  return false;
}

}  // namespace scene_test
