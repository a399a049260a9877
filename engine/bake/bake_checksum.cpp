// The bake file's checksum (bake_file.h: bakeChecksum).
#include <algorithm>

#include "engine/bake/bake_file.h"
#include "engine/bake/bake_file_bytes.h"

namespace bounce::bake {
namespace detail {
namespace {

constexpr uint64_t kFnvOffset = 0xcbf29ce484222325ull;
constexpr uint64_t kFnvPrime = 0x100000001b3ull;
// The word lanes multiply by an odd constant with many set bits (FNV's prime has few, which
// mixes 8-byte words poorly); the xor-shift spreads high bits down. Both steps are bijective.
constexpr uint64_t kWordPrime = 0x9e3779b97f4a7c15ull;

}  // namespace

Checksum::Checksum() {
  for (int i = 0; i < 4; ++i) lane_[i] = kFnvOffset + uint64_t(i) * kWordPrime;
}

void Checksum::update(const void* data, size_t n) {
  if (n == 0) return;
  auto* p = static_cast<const uint8_t*>(data);
  length_ += n;
  if (pendingBytes_ > 0) {
    const size_t take = std::min(32 - pendingBytes_, n);
    std::memcpy(pending_ + pendingBytes_, p, take);
    pendingBytes_ += take;
    p += take;
    n -= take;
    if (pendingBytes_ < 32) return;
    block(pending_);
    pendingBytes_ = 0;
  }
  for (; n >= 32; p += 32, n -= 32) block(p);
  std::memcpy(pending_, p, n);
  pendingBytes_ = n;
}

uint64_t Checksum::finish() const {
  uint64_t lane[4] = {lane_[0], lane_[1], lane_[2], lane_[3]};
  for (size_t i = 0; i < pendingBytes_; ++i) lane[0] = (lane[0] ^ pending_[i]) * kFnvPrime;
  uint64_t r = (kFnvOffset ^ length_) * kFnvPrime;
  for (uint64_t h : lane) {
    r = (r ^ h) * kWordPrime;
    r ^= r >> 29;
  }
  // murmur3's 64-bit finaliser
  r ^= r >> 33;
  r *= 0xff51afd7ed558ccdull;
  r ^= r >> 33;
  r *= 0xc4ceb9fe1a85ec53ull;
  r ^= r >> 33;
  return r;
}

void Checksum::block(const uint8_t* p) {
  for (int i = 0; i < 4; ++i) {
    const uint64_t h = (lane_[i] ^ loadLittle<uint64_t>(p + 8 * i)) * kWordPrime;
    lane_[i] = h ^ (h >> 32);
  }
}

}  // namespace detail

uint64_t bakeChecksum(const void* data, size_t bytes) {
  detail::Checksum sum;
  sum.update(data, bytes);
  return sum.finish();
}

}  // namespace bounce::bake
