#include "engine/scene/gltf_accessors.h"

#include "engine/scene/load_context.h"

#include <algorithm>
#include <cstring>

namespace bounce::scene::detail {
namespace {

// Upper bound on elements * components for accessors that are not backed by a buffer (all
// zeros, or sparse): keeps a hostile "count" from allocating without limit.
constexpr uint64_t kMaxUnbackedValues = uint64_t(1) << 24;

size_t componentSize(int componentType) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;  // INT and DOUBLE are not glTF 2.0 accessor component types
  }
}

const char* typeName(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown";
  }
}

// A checked run of `count` elements of `elementSize` bytes, `stride` apart, in a buffer.
struct ByteRun {
  const uint8_t* data = nullptr;  // null: not backed by a buffer (zeros)
  size_t stride = 0;
};

struct Checked {
  const tinygltf::Model& model;
  const LoadContext& ctx;
  std::string where;  // "<path> (accessor N)"

  [[noreturn]] void fail(const std::string& problem) const { ctx.fail(where, problem); }

  // Checks bufferView `viewIndex` against its buffer; returns the view's bytes.
  ByteSpan view(int viewIndex, const char* role) const {
    if (viewIndex < 0 || size_t(viewIndex) >= model.bufferViews.size())
      fail(std::string(role) + " bufferView " + std::to_string(viewIndex) + " does not exist (" +
           std::to_string(model.bufferViews.size()) + " bufferViews)");
    const tinygltf::BufferView& v = model.bufferViews[size_t(viewIndex)];
    if (v.buffer < 0 || size_t(v.buffer) >= model.buffers.size())
      fail(indexed("bufferViews", size_t(viewIndex)) + " refers to buffer " +
           std::to_string(v.buffer) + " which does not exist");
    const tinygltf::Buffer& buffer = model.buffers[size_t(v.buffer)];
    uint64_t bufferSize = buffer.data.size();
    if (v.byteLength > bufferSize || v.byteOffset > bufferSize - v.byteLength)
      fail(indexed("bufferViews", size_t(viewIndex)) + " (byteOffset " +
           std::to_string(v.byteOffset) + ", byteLength " + std::to_string(v.byteLength) +
           ") runs past the end of buffers[" + std::to_string(v.buffer) + "] (" +
           std::to_string(bufferSize) + " bytes)");
    return {buffer.data.data() + v.byteOffset, v.byteLength};
  }

  // Checks `count` elements of `elementSize` bytes at `offset` inside bufferView `viewIndex`,
  // `stride` apart: the view's byteStride where allowed and set, else packed.
  ByteRun run(int viewIndex, uint64_t offset, uint64_t count, uint64_t elementSize,
              bool allowStride, const char* role) const {
    ByteSpan bytes = view(viewIndex, role);
    const tinygltf::BufferView& v = model.bufferViews[size_t(viewIndex)];
    uint64_t stride = (allowStride && v.byteStride != 0) ? v.byteStride : elementSize;
    if (stride < elementSize)
      fail(indexed("bufferViews", size_t(viewIndex)) + " byteStride " + std::to_string(stride) +
           " is smaller than the element size " + std::to_string(elementSize));
    // count < 2^32 and stride <= 252 (tinygltf checks it), so this cannot overflow
    uint64_t span = (count - 1) * stride + elementSize;
    if (offset > bytes.size || span > bytes.size - offset)
      fail(std::string(role) + " bytes [" + std::to_string(offset) + ", " +
           std::to_string(offset + span) + ") run past the end of " +
           indexed("bufferViews", size_t(viewIndex)) + " (byteLength " +
           std::to_string(bytes.size) + ")");
    return {bytes.data + offset, size_t(stride)};
  }
};

template <typename T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// Component -> float, normalized as the spec's table in 3.11 (KHR_mesh_quantization too).
float componentToFloat(const uint8_t* p, int componentType, bool normalized) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return load<float>(p);
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      float v = float(load<int8_t>(p));
      return normalized ? std::max(v / 127.0f, -1.0f) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      float v = float(load<uint8_t>(p));
      return normalized ? v / 255.0f : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      float v = float(load<int16_t>(p));
      return normalized ? std::max(v / 32767.0f, -1.0f) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      float v = float(load<uint16_t>(p));
      return normalized ? v / 65535.0f : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      float v = float(load<uint32_t>(p));
      return normalized ? v / 4294967295.0f : v;
    }
    default: return 0.0f;  // excluded by the caller
  }
}

uint32_t indexComponent(const uint8_t* p, int componentType) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return load<uint8_t>(p);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return load<uint16_t>(p);
    default: return load<uint32_t>(p);
  }
}

const tinygltf::Accessor& accessorAt(const tinygltf::Model& model, int index,
                                     const std::string& path, const LoadContext& ctx) {
  if (index < 0 || size_t(index) >= model.accessors.size())
    ctx.fail(path, "accessor " + std::to_string(index) + " does not exist (" +
                       std::to_string(model.accessors.size()) + " accessors)");
  const tinygltf::Accessor& a = model.accessors[size_t(index)];
  if (a.count == 0 || a.count >= (size_t(1) << 32))
    ctx.fail(path + " (accessor " + std::to_string(index) + ")",
             "count " + std::to_string(a.count) + " is outside [1, 2^32)");
  return a;
}

// Reads accessor elements as `components` values each through `convert(ptr)`, applying sparse
// substitutions; returns count * components values.
template <typename T, typename Convert>
std::vector<T> readElements(const Checked& c, const tinygltf::Accessor& a, size_t components,
                            size_t compSize, Convert convert) {
  const uint64_t elementSize = components * compSize;
  std::vector<T> out;
  if (a.bufferView >= 0) {
    ByteRun r = c.run(a.bufferView, a.byteOffset, a.count, elementSize, true, "accessor");
    out.resize(a.count * components);
    for (size_t i = 0; i < a.count; ++i) {
      const uint8_t* p = r.data + i * r.stride;
      for (size_t k = 0; k < components; ++k) out[i * components + k] = convert(p + k * compSize);
    }
  } else {
    if (uint64_t(a.count) * components > kMaxUnbackedValues)
      c.fail("count " + std::to_string(a.count) + " is too large for an accessor without bufferView");
    out.assign(a.count * components, T(0));  // spec: no bufferView means zeros
  }
  if (a.sparse.isSparse) {
    const auto& s = a.sparse;
    if (s.count < 1 || size_t(s.count) > a.count)
      c.fail("sparse.count " + std::to_string(s.count) + " is outside [1, " + std::to_string(a.count) + "]");
    size_t indexSize = componentSize(s.indices.componentType);
    if (indexSize == 0 || s.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT)
      c.fail("sparse.indices.componentType " + std::to_string(s.indices.componentType) +
             " is not an unsigned integer type");
    if (s.indices.byteOffset < 0 || s.values.byteOffset < 0)
      c.fail("sparse byteOffset is negative");
    ByteRun idx = c.run(s.indices.bufferView, uint64_t(s.indices.byteOffset), uint64_t(s.count),
                        indexSize, false, "sparse.indices");
    ByteRun val = c.run(s.values.bufferView, uint64_t(s.values.byteOffset), uint64_t(s.count),
                        elementSize, false, "sparse.values");
    for (size_t i = 0; i < size_t(s.count); ++i) {
      uint32_t target = indexComponent(idx.data + i * idx.stride, s.indices.componentType);
      if (target >= a.count)
        c.fail("sparse.indices[" + std::to_string(i) + "] = " + std::to_string(target) +
               " is out of range (count " + std::to_string(a.count) + ")");
      const uint8_t* p = val.data + i * val.stride;
      for (size_t k = 0; k < components; ++k) out[target * components + k] = convert(p + k * compSize);
    }
  }
  return out;
}

}  // namespace

ByteSpan bufferViewBytes(const tinygltf::Model& model, int viewIndex, const std::string& path,
                         const LoadContext& ctx) {
  return Checked{model, ctx, path}.view(viewIndex, "image");
}

std::vector<float> readFloatAccessor(const tinygltf::Model& model, int index, int expectedType,
                                     const std::string& path, const LoadContext& ctx) {
  const tinygltf::Accessor& a = accessorAt(model, index, path, ctx);
  Checked c{model, ctx, path + " (accessor " + std::to_string(index) + ")"};
  if (a.type != expectedType)
    c.fail(std::string("type ") + typeName(a.type) + ", expected " + typeName(expectedType));
  size_t compSize = componentSize(a.componentType);
  if (compSize == 0) c.fail("componentType " + std::to_string(a.componentType) + " is not valid");
  size_t components = size_t(tinygltf::GetNumComponentsInType(uint32_t(a.type)));
  int type = a.componentType;
  bool normalized = a.normalized;
  return readElements<float>(c, a, components, compSize, [type, normalized](const uint8_t* p) {
    return componentToFloat(p, type, normalized);
  });
}

std::vector<uint32_t> readIndexAccessor(const tinygltf::Model& model, int index,
                                        const std::string& path, const LoadContext& ctx) {
  const tinygltf::Accessor& a = accessorAt(model, index, path, ctx);
  Checked c{model, ctx, path + " (accessor " + std::to_string(index) + ")"};
  if (a.type != TINYGLTF_TYPE_SCALAR)
    c.fail(std::string("type ") + typeName(a.type) + ", expected SCALAR");
  int type = a.componentType;
  if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    c.fail("componentType " + std::to_string(type) + " is not unsigned byte, short or int");
  return readElements<uint32_t>(c, a, 1, componentSize(type),
                                [type](const uint8_t* p) { return indexComponent(p, type); });
}

}  // namespace bounce::scene::detail
