#pragma once
// Bounds-checked reading of glTF accessors (tinygltf 2.7 checks none of: accessor within its
// bufferView, bufferView within its buffer, stride >= element size, sparse indices in range).
// Spec: glTF 2.0 sections 3.6 (buffers, buffer views, accessors) and 3.6.2.3 (sparse).
#include <tiny_gltf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bounce::scene::detail {

struct LoadContext;

// Reads accessor `index` (referenced from element `path`, e.g.
// "meshes[0].primitives[1].attributes.NORMAL") as `count * components` floats, where the
// accessor's type must be `expectedType` (TINYGLTF_TYPE_SCALAR/VEC2/VEC3/VEC4). Any component
// type is accepted; normalized integers map to [0,1] / [-1,1] as the spec says. Sparse
// substitutions are applied. Throws bounce::Error naming path and accessor.
std::vector<float> readFloatAccessor(const tinygltf::Model& model, int index, int expectedType,
                                     const std::string& path, const LoadContext& ctx);

// Reads an index accessor (SCALAR, unsigned byte/short/int).
std::vector<uint32_t> readIndexAccessor(const tinygltf::Model& model, int index,
                                        const std::string& path, const LoadContext& ctx);

// The bytes of bufferView `viewIndex` (e.g. an embedded image), checked against its buffer.
struct ByteSpan {
  const uint8_t* data = nullptr;
  size_t size = 0;
};
ByteSpan bufferViewBytes(const tinygltf::Model& model, int viewIndex, const std::string& path,
                         const LoadContext& ctx);

}  // namespace bounce::scene::detail
