#pragma once
// The bytes of a bake file (private to engine/bake; the layout is in bake_file.h): little-endian
// loads and stores, the payload checksum, and the constants its reading and writing share.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace bounce::bake::detail {

constexpr char kBakeMagic[8] = {'B', 'O', 'U', 'N', 'C', 'E', 'B', 'K'};
constexpr size_t kBakeChunk = size_t(1) << 20;  // bytes read, written and checksummed at once
constexpr size_t kMaxStageName = 256;

// Sizes in the file of the composite elements (field by field, no padding).
constexpr uint64_t kPatchBytes = 16 * 4;
constexpr uint64_t kSampleBytes = 6 * 4;
constexpr uint64_t kVertexWeightBytes = 8 * 4;
constexpr uint64_t kMinStageBytes = 4 + 8;

constexpr bool kLittle = std::endian::native == std::endian::little;

template <class T>
T byteSwap(T v) {
  static_assert(std::is_trivially_copyable_v<T> && (sizeof(T) == 1 || sizeof(T) == 4 || sizeof(T) == 8));
  if constexpr (sizeof(T) == 4) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    u = __builtin_bswap32(u);
    std::memcpy(&v, &u, 4);
  } else if constexpr (sizeof(T) == 8) {
    uint64_t u;
    std::memcpy(&u, &v, 8);
    u = __builtin_bswap64(u);
    std::memcpy(&v, &u, 8);
  }
  return v;
}

template <class T>
T fromLittle(T v) {
  if constexpr (kLittle) return v;
  else return byteSwap(v);
}

template <class T>
T loadLittle(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return fromLittle(v);
}

template <class T>
void storeLittle(uint8_t* p, T v) {
  v = fromLittle(v);  // the swap is its own inverse
  std::memcpy(p, &v, sizeof(T));
}

// bakeChecksum() (bake_file.h) over bytes given in pieces of any size.
class Checksum {
 public:
  Checksum();
  void update(const void* data, size_t n);
  uint64_t finish() const;

 private:
  void block(const uint8_t* p);

  uint64_t lane_[4];
  uint8_t pending_[32] = {};
  size_t pendingBytes_ = 0;
  uint64_t length_ = 0;
};

}  // namespace bounce::bake::detail
