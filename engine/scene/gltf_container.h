#pragma once
// Reading a .gltf / .glb file into memory and the checks tinygltf 2.7 does not make before
// parsing: GLB header and chunk bounds, and JSON nesting depth (its recursive JSON-to-Value
// conversion overflows the stack on deeply nested input).
// GLB layout: https://registry.khronos.org/glTF/specs/2.0/glTF-2.0.html#binary-gltf-layout
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

namespace bounce::scene::detail {

struct LoadContext;

constexpr size_t kMaxJsonNesting = 64;

// Deepest nesting of [ and { in `json`, ignoring brackets inside strings. Stops scanning at
// the first position where the depth exceeds `limit` and reports it through `where`.
size_t jsonNestingDepth(std::string_view json, size_t limit, size_t* where = nullptr);

struct GltfBytes {
  std::vector<uint8_t> bytes;  // the whole file
  bool binary = false;         // GLB container
  std::string_view json;       // the JSON text (the whole file, or the GLB JSON chunk)
};

// Reads the file and checks the container and JSON nesting; throws bounce::Error.
GltfBytes readGltfBytes(const std::filesystem::path& path, const LoadContext& ctx);

}  // namespace bounce::scene::detail
