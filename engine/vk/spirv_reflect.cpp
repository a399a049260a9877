#include "engine/vk/spirv_reflect.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>

#include "engine/error.h"

namespace bounce::vk {
namespace {

// The SPIR-V numbers the reader needs (SPIR-V specification, unified1 grammar).
constexpr uint32_t kMagic = 0x07230203;
constexpr size_t kHeaderWords = 5;  // magic, version, generator, id bound, schema

enum Op : uint32_t {
  OpEntryPoint = 15,
  OpExecutionMode = 16,
  OpTypeBool = 20,
  OpTypeInt = 21,
  OpTypeFloat = 22,
  OpTypeVector = 23,
  OpTypeMatrix = 24,
  OpTypeImage = 25,
  OpTypeSampler = 26,
  OpTypeSampledImage = 27,
  OpTypeArray = 28,
  OpTypeRuntimeArray = 29,
  OpTypeStruct = 30,
  OpTypePointer = 32,
  OpConstant = 43,
  OpConstantComposite = 44,
  OpSpecConstant = 50,
  OpSpecConstantComposite = 51,
  OpVariable = 59,
  OpDecorate = 71,
  OpMemberDecorate = 72,
  OpExecutionModeId = 331,
  OpTypeAccelerationStructureKHR = 5341,
};

enum Decoration : uint32_t {
  DecorationBlock = 2,
  DecorationBufferBlock = 3,
  DecorationRowMajor = 4,
  DecorationArrayStride = 6,
  DecorationMatrixStride = 7,
  DecorationBuiltIn = 11,
  DecorationBinding = 33,
  DecorationDescriptorSet = 34,
  DecorationOffset = 35,
};

enum StorageClass : uint32_t {
  StorageClassUniformConstant = 0,
  StorageClassUniform = 2,
  StorageClassPushConstant = 9,
  StorageClassStorageBuffer = 12,
  StorageClassPhysicalStorageBuffer = 5349,
};

constexpr uint32_t kBuiltInWorkgroupSize = 25;
constexpr uint32_t kModeLocalSize = 17, kModeLocalSizeId = 38;
constexpr uint32_t kDimBuffer = 5, kDimSubpassData = 6;
constexpr int kMaxTypeDepth = 32;  // nesting of arrays and structs; deeper is a cycle in broken words

struct Instruction {
  std::span<const uint32_t> words;  // words[0]: word count << 16 | opcode
  size_t at = 0;                    // index of words[0] in the module
  uint32_t opcode() const { return words[0] & 0xffffu; }
};

struct Decorations {
  std::optional<uint32_t> set, binding, builtIn;
  bool block = false, bufferBlock = false;
  uint32_t arrayStride = 0;
};

struct MemberLayout {
  std::optional<uint32_t> offset;
  uint32_t matrixStride = 0;
  bool rowMajor = false;
};

struct Variable {
  uint32_t id, pointerType, storageClass;
};

// The storage classes of descriptor-backed resources (the rest: inputs, outputs, workgroup,
// private and function memory, push constants).
bool holdsDescriptors(uint32_t storageClass) {
  return storageClass == StorageClassUniformConstant || storageClass == StorageClassUniform ||
         storageClass == StorageClassStorageBuffer;
}

struct EntryPoint {
  uint32_t model, id;
};

std::string hex(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

const char* descriptorTypeName(VkDescriptorType t) {
  switch (t) {
    case VK_DESCRIPTOR_TYPE_SAMPLER: return "sampler";
    case VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER: return "combined image sampler";
    case VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE: return "sampled image";
    case VK_DESCRIPTOR_TYPE_STORAGE_IMAGE: return "storage image";
    case VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER: return "uniform texel buffer";
    case VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER: return "storage texel buffer";
    case VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER: return "uniform buffer";
    case VK_DESCRIPTOR_TYPE_STORAGE_BUFFER: return "storage buffer";
    case VK_DESCRIPTOR_TYPE_INPUT_ATTACHMENT: return "input attachment";
    case VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR: return "acceleration structure";
    default: return "other";
  }
}

// The module's declarations, gathered in one pass over its instructions (those the layout does
// not need, function bodies included, pass by unread).
class Module {
 public:
  Module(std::span<const uint32_t> words, std::string_view name) : name_(name) { read(words); }

  SpirvReflection reflect() const {
    if (entryPoints_.size() != 1)
      fail(entryPoints_.empty() ? std::string("no entry point")
                                : std::to_string(entryPoints_.size()) + " entry points; one expected");
    SpirvReflection r;
    r.stage = stageOf(entryPoints_[0].model);
    std::map<uint32_t, vk::Binding> bindings;
    for (const Variable& v : variables_) {
      const uint32_t pointee = pointeeOf(v);
      if (v.storageClass == StorageClassPushConstant) {
        r.pushConstantBytes = std::max(r.pushConstantBytes, sizeOf(pointee, MemberLayout{}, 0));
      } else if (holdsDescriptors(v.storageClass)) {
        addBinding(bindings, v, pointee, r.stage);
      } else if (decorationsOf(v.id).binding) {
        fail("variable %" + std::to_string(v.id) + " has a Binding in storage class " +
             std::to_string(v.storageClass) + ": cannot tell its descriptor type");
      }
    }
    for (const auto& [binding, b] : bindings) r.bindings.push_back(b);
    if (r.stage == VK_SHADER_STAGE_COMPUTE_BIT) r.localSize = localSize();
    return r;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw Error("SPIR-V of " + name_ + ": " + what); }

  void read(std::span<const uint32_t> words) {
    if (words.size() < kHeaderWords)
      fail("not SPIR-V: " + std::to_string(words.size()) + " words, fewer than the " +
           std::to_string(kHeaderWords) + "-word header");
    if (words[0] != kMagic) fail("not SPIR-V: bad magic number " + hex(words[0]) + " (expected " + hex(kMagic) + ")");
    for (size_t at = kHeaderWords; at < words.size();) {
      const uint32_t count = words[at] >> 16;
      if (count == 0) fail("malformed instruction at word " + std::to_string(at) + ": a word count of 0");
      if (count > words.size() - at)
        fail("truncated instruction at word " + std::to_string(at) + ": " + std::to_string(count) + " words, " +
             std::to_string(words.size() - at) + " left");
      record(Instruction{words.subspan(at, count), at});
      at += count;
    }
  }

  // Fails unless `in` has at least `count` words (the operands its opcode or decoration needs).
  void need(const Instruction& in, size_t count) const {
    if (in.words.size() < count)
      fail("truncated instruction at word " + std::to_string(in.at) + ": opcode " + std::to_string(in.opcode()) +
           " needs " + std::to_string(count) + " words, has " + std::to_string(in.words.size()));
  }

  void record(const Instruction& in) {
    const auto& w = in.words;
    if (const size_t words = typeWords(in.opcode())) {
      need(in, words);
      types_[w[1]] = in;
      return;
    }
    switch (in.opcode()) {
      case OpEntryPoint:
        need(in, 4);
        entryPoints_.push_back({w[1], w[2]});
        break;
      case OpExecutionMode:
      case OpExecutionModeId:
        need(in, 3);
        modes_.push_back(in);
        break;
      case OpConstant:
      case OpSpecConstant:
        need(in, 4);
        constants_[w[2]] = w[3];  // the low word: lengths and sizes fit in 32 bits
        break;
      case OpConstantComposite:
      case OpSpecConstantComposite:
        need(in, 3);
        composites_[w[2]] = w.subspan(3);
        break;
      case OpVariable:
        need(in, 4);
        variables_.push_back({w[2], w[1], w[3]});
        break;
      case OpDecorate: recordDecoration(in); break;
      case OpMemberDecorate: recordMemberDecoration(in); break;
      default: break;
    }
  }

  // The words a type declaration needs at least (up to the operands read here); 0 for an
  // opcode that declares no type the reader uses.
  static size_t typeWords(uint32_t opcode) {
    switch (opcode) {
      case OpTypeInt: case OpTypeVector: case OpTypeMatrix: case OpTypeArray: case OpTypePointer: return 4;
      case OpTypeFloat: case OpTypeSampledImage: case OpTypeRuntimeArray: return 3;
      case OpTypeImage: return 9;
      case OpTypeBool: case OpTypeSampler: case OpTypeStruct: case OpTypeAccelerationStructureKHR: return 2;
      default: return 0;
    }
  }

  void recordDecoration(const Instruction& in) {
    need(in, 3);
    const auto& w = in.words;
    Decorations& d = decorations_[w[1]];
    switch (w[2]) {
      case DecorationBlock: d.block = true; break;
      case DecorationBufferBlock: d.bufferBlock = true; break;
      case DecorationDescriptorSet: need(in, 4); d.set = w[3]; break;
      case DecorationBinding: need(in, 4); d.binding = w[3]; break;
      case DecorationArrayStride: need(in, 4); d.arrayStride = w[3]; break;
      case DecorationBuiltIn: need(in, 4); d.builtIn = w[3]; break;
      default: break;
    }
  }

  void recordMemberDecoration(const Instruction& in) {
    need(in, 4);
    const auto& w = in.words;
    MemberLayout& m = members_[{w[1], w[2]}];
    switch (w[3]) {
      case DecorationOffset: need(in, 5); m.offset = w[4]; break;
      case DecorationMatrixStride: need(in, 5); m.matrixStride = w[4]; break;
      case DecorationRowMajor: m.rowMajor = true; break;
      default: break;
    }
  }

  const Instruction& type(uint32_t id) const {
    const auto it = types_.find(id);
    if (it == types_.end()) fail("reference to undefined type %" + std::to_string(id));
    return it->second;
  }

  uint32_t constant(uint32_t id) const {
    const auto it = constants_.find(id);
    if (it == constants_.end()) fail("reference to %" + std::to_string(id) + ", which is not a constant");
    return it->second;
  }

  const Decorations& decorationsOf(uint32_t id) const {
    static const Decorations none;
    const auto it = decorations_.find(id);
    return it == decorations_.end() ? none : it->second;
  }

  uint32_t pointeeOf(const Variable& v) const {
    const Instruction& p = type(v.pointerType);
    if (p.opcode() != OpTypePointer)
      fail("variable %" + std::to_string(v.id) + " has type %" + std::to_string(v.pointerType) + ", not a pointer");
    return p.words[3];
  }

  VkShaderStageFlagBits stageOf(uint32_t model) const {
    switch (model) {
      case 0: return VK_SHADER_STAGE_VERTEX_BIT;
      case 1: return VK_SHADER_STAGE_TESSELLATION_CONTROL_BIT;
      case 2: return VK_SHADER_STAGE_TESSELLATION_EVALUATION_BIT;
      case 3: return VK_SHADER_STAGE_GEOMETRY_BIT;
      case 4: return VK_SHADER_STAGE_FRAGMENT_BIT;
      case 5: return VK_SHADER_STAGE_COMPUTE_BIT;
      default: fail("entry point of execution model " + std::to_string(model) + ", not a graphics or compute stage");
    }
  }

  void addBinding(std::map<uint32_t, vk::Binding>& bindings, const Variable& v, uint32_t pointee,
                  VkShaderStageFlagBits stage) const {
    const Decorations& d = decorationsOf(v.id);
    if (!d.binding) fail("resource variable %" + std::to_string(v.id) + " has no Binding decoration");
    const uint32_t set = d.set.value_or(0);
    if (set != 0)
      fail("binding " + std::to_string(*d.binding) + " is in descriptor set " + std::to_string(set) +
           "; only set 0 is supported (one push-descriptor set per pipeline)");
    uint32_t base = pointee, count = 1;
    for (int depth = 0;; ++depth) {
      if (depth > kMaxTypeDepth) fail("type %" + std::to_string(pointee) + " nests too deeply");
      const Instruction& t = type(base);
      if (t.opcode() == OpTypeArray) count *= constant(t.words[3]);
      else if (t.opcode() == OpTypeRuntimeArray) count = 0;
      else break;
      base = t.words[2];
    }
    const VkDescriptorType descriptor = descriptorType(v, base, *d.binding);
    const auto [it, added] = bindings.try_emplace(*d.binding, vk::Binding{*d.binding, descriptor, stage, count});
    if (!added && it->second.type != descriptor)  // aliased declarations must agree
      fail("binding " + std::to_string(*d.binding) + " is declared as both a " + descriptorTypeName(it->second.type) +
           " and a " + descriptorTypeName(descriptor));
    if (!added) it->second.count = std::max(it->second.count, count);
  }

  VkDescriptorType descriptorType(const Variable& v, uint32_t base, uint32_t binding) const {
    const Instruction& t = type(base);
    std::optional<VkDescriptorType> found;
    if (v.storageClass == StorageClassStorageBuffer && t.opcode() == OpTypeStruct)
      found = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    else if (v.storageClass == StorageClassUniform && t.opcode() == OpTypeStruct && decorationsOf(base).bufferBlock)
      found = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    else if (v.storageClass == StorageClassUniform && t.opcode() == OpTypeStruct && decorationsOf(base).block)
      found = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    else if (v.storageClass == StorageClassUniformConstant)
      found = opaqueDescriptorType(t);
    if (!found)
      fail("binding " + std::to_string(binding) + " (variable %" + std::to_string(v.id) + ", storage class " +
           std::to_string(v.storageClass) + ", type opcode " + std::to_string(t.opcode()) +
           "): cannot tell its descriptor type");
    return *found;
  }

  // Samplers, images, texel buffers and acceleration structures (UniformConstant variables).
  std::optional<VkDescriptorType> opaqueDescriptorType(const Instruction& t) const {
    switch (t.opcode()) {
      case OpTypeSampler: return VK_DESCRIPTOR_TYPE_SAMPLER;
      case OpTypeAccelerationStructureKHR: return VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR;
      case OpTypeSampledImage: {  // glslang's samplerBuffer is a sampled buffer image: a texel buffer
        const Instruction& image = type(t.words[2]);
        const bool buffer = image.opcode() == OpTypeImage && image.words[3] == kDimBuffer;
        return buffer ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER : VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
      }
      case OpTypeImage: {
        const uint32_t dim = t.words[3], sampled = t.words[7];  // sampled: 1 with a sampler, 2 storage
        if (dim == kDimSubpassData) return VK_DESCRIPTOR_TYPE_INPUT_ATTACHMENT;
        const bool buffer = dim == kDimBuffer;
        if (sampled == 1) return buffer ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER : VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE;
        if (sampled == 2) return buffer ? VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;
        return std::nullopt;  // 0: known at run time only
      }
      default: return std::nullopt;
    }
  }

  // Bytes from the start of a value of type `id` to the end of its last member, as laid out by
  // the Offset, ArrayStride and MatrixStride decorations (the push-constant range it needs).
  uint32_t sizeOf(uint32_t id, const MemberLayout& layout, int depth) const {
    if (depth > kMaxTypeDepth) fail("type %" + std::to_string(id) + " nests too deeply");
    const Instruction& t = type(id);
    const auto& w = t.words;
    switch (t.opcode()) {
      case OpTypeInt:
      case OpTypeFloat: return w[2] / 8;
      case OpTypeVector: return w[3] * sizeOf(w[2], layout, depth + 1);
      case OpTypeMatrix: {
        if (layout.matrixStride == 0) fail("matrix %" + std::to_string(id) + " in a block without a MatrixStride");
        const Instruction& column = type(w[2]);
        if (column.opcode() != OpTypeVector) fail("matrix %" + std::to_string(id) + " of a non-vector column type");
        return (layout.rowMajor ? column.words[3] : w[3]) * layout.matrixStride;
      }
      case OpTypeArray: {
        const uint32_t stride = decorationsOf(id).arrayStride;
        if (stride == 0) fail("array %" + std::to_string(id) + " in a block without an ArrayStride");
        return constant(w[3]) * stride;
      }
      case OpTypeStruct: return structExtent(id, w.subspan(2), depth);
      case OpTypePointer:
        if (w[2] == StorageClassPhysicalStorageBuffer) return 8;  // a buffer device address
        break;
      default: break;
    }
    fail("type %" + std::to_string(id) + " (opcode " + std::to_string(t.opcode()) + ") cannot be sized in a block");
  }

  // The end of a struct's last-ending member.
  uint32_t structExtent(uint32_t id, std::span<const uint32_t> memberTypes, int depth) const {
    uint32_t end = 0;
    for (uint32_t m = 0; m < memberTypes.size(); ++m) {
      const auto it = members_.find({id, m});
      if (it == members_.end() || !it->second.offset)
        fail("member " + std::to_string(m) + " of block %" + std::to_string(id) + " has no Offset");
      end = std::max(end, *it->second.offset + sizeOf(memberTypes[m], it->second, depth + 1));
    }
    return end;
  }

  // The entry point's LocalSize, or its LocalSizeId constants; a constant decorated
  // WorkgroupSize overrides both, as the specification says.
  std::array<uint32_t, 3> localSize() const {
    std::array<uint32_t, 3> size{};
    for (const Instruction& mode : modes_) {
      const auto& w = mode.words;
      if (w[1] != entryPoints_[0].id) continue;
      const bool literal = mode.opcode() == OpExecutionMode && w[2] == kModeLocalSize;
      const bool ids = mode.opcode() == OpExecutionModeId && w[2] == kModeLocalSizeId;
      if (!literal && !ids) continue;
      need(mode, 6);
      for (int k = 0; k < 3; ++k) size[k] = literal ? w[3 + k] : constant(w[3 + k]);
    }
    for (const auto& [id, constituents] : composites_) {
      if (decorationsOf(id).builtIn != kBuiltInWorkgroupSize) continue;
      if (constituents.size() != 3) fail("the WorkgroupSize constant %" + std::to_string(id) + " has not 3 components");
      for (int k = 0; k < 3; ++k) size[k] = constant(constituents[k]);
    }
    return size;
  }

  std::string name_;
  std::vector<EntryPoint> entryPoints_;
  std::vector<Instruction> modes_;
  std::vector<Variable> variables_;
  std::unordered_map<uint32_t, Instruction> types_;
  std::unordered_map<uint32_t, uint32_t> constants_;
  std::unordered_map<uint32_t, std::span<const uint32_t>> composites_;
  std::unordered_map<uint32_t, Decorations> decorations_;
  std::map<std::pair<uint32_t, uint32_t>, MemberLayout> members_;
};

}  // namespace

SpirvReflection reflectSpirv(std::span<const uint32_t> spirv, std::string_view name) {
  return Module(spirv, name).reflect();
}

}  // namespace bounce::vk
