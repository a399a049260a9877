#include "engine/scene/gltf_container.h"

#include "engine/scene/load_context.h"

#include <cstring>
#include <fstream>

namespace bounce::scene::detail {

size_t jsonNestingDepth(std::string_view json, size_t limit, size_t* where) {
  size_t depth = 0, deepest = 0;
  bool inString = false;
  for (size_t i = 0; i < json.size(); ++i) {
    char c = json[i];
    if (inString) {
      if (c == '\\') ++i;  // skip the escaped character (it may be a quote)
      else if (c == '"') inString = false;
      continue;
    }
    if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (depth > limit) {
        if (where) *where = i;
        return deepest;
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

static uint32_t readU32(const uint8_t* p) {  // GLB is little-endian, as is every target here
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

GltfBytes readGltfBytes(const std::filesystem::path& path, const LoadContext& ctx) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    ctx.fail("", std::filesystem::exists(path, ec) ? "not a regular file" : "file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) ctx.fail("", "cannot open for reading");
  GltfBytes out;
  in.seekg(0, std::ios::end);
  std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  // tinygltf takes 32-bit lengths
  if (size < 0 || uint64_t(size) >= (uint64_t(1) << 32)) ctx.fail("", "larger than 4 GiB");
  out.bytes.resize(size_t(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(out.bytes.data()), size))
    ctx.fail("", "read error");
  if (out.bytes.empty()) ctx.fail("", "file is empty");

  const uint8_t* b = out.bytes.data();
  out.binary = out.bytes.size() >= 4 && std::memcmp(b, "glTF", 4) == 0;
  if (!out.binary) {
    out.json = std::string_view(reinterpret_cast<const char*>(b), out.bytes.size());
  } else {
    if (out.bytes.size() < 20) ctx.fail("GLB header", "file shorter than the 20-byte GLB header");
    uint32_t version = readU32(b + 4), length = readU32(b + 8);
    uint32_t jsonLength = readU32(b + 12), jsonType = readU32(b + 16);
    if (version != 2) ctx.fail("GLB header", "version " + std::to_string(version) + ", expected 2");
    if (length > out.bytes.size())
      ctx.fail("GLB header", "length " + std::to_string(length) + " exceeds file size " +
                                 std::to_string(out.bytes.size()));
    if (jsonType != 0x4E4F534Au) ctx.fail("GLB chunk 0", "first chunk is not JSON");
    if (uint64_t(jsonLength) + 20 > length)
      ctx.fail("GLB chunk 0", "JSON chunk length " + std::to_string(jsonLength) +
                                  " runs past the GLB length " + std::to_string(length));
    out.json = std::string_view(reinterpret_cast<const char*>(b + 20), jsonLength);
  }

  size_t where = 0;
  if (jsonNestingDepth(out.json, kMaxJsonNesting, &where) > kMaxJsonNesting)
    ctx.fail("JSON", "nesting deeper than " + std::to_string(kMaxJsonNesting) +
                         " levels at byte " + std::to_string(where));
  return out;
}

}  // namespace bounce::scene::detail
