#include "passes/local_matrix/local_gather.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <chrono>
#include <string>

#include <glm/gtc/packing.hpp>

#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_local_emission_comp.spv.h"
#include "gi_local_gather_comp.spv.h"
#include "gi_local_gather_half_comp.spv.h"
#include "gi_local_irradiance_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {
namespace {

constexpr uint32_t kFree = 0xffffffffu;

// The staged buffers, in the order of their bindings' use.
enum Which { kSlots, kAlbedo, kOutsideStart, kOutside, kRowStart, kRows, kR, kG, kB, kMembers, kScales, kStagedCount };
const char* const kNames[kStagedCount] = {
    "gi local slots",       "gi local albedo",      "gi local outside rows", "gi local outside",
    "gi local rows",        "gi local row entries", "gi local resolvent r",  "gi local resolvent g",
    "gi local resolvent b", "gi local members",     "gi local row scales"};

// Row i of R - I of one channel as halves of the row scaled to its largest entry (padded
// entries 0), and that scale: the half-precision layout of gi_local_gather_half.comp.
float packRow(const float* r, uint32_t i, uint32_t n, uint32_t padded, uint16_t* out) {
  float largest = 0;
  for (uint32_t j = 0; j < n; ++j) largest = std::max(largest, std::abs(r[j] - (j == i ? 1.0f : 0.0f)));
  const float scale = largest > 0 ? largest : 1.0f;
  for (uint32_t j = 0; j < padded; ++j) {
    const float m = j < n ? r[j] - (j == i ? 1.0f : 0.0f) : 0.0f;
    out[j] = uint16_t(glm::packHalf1x16(m / scale));
  }
  return scale;
}

}  // namespace

struct LocalGather::Staged {
  vk::Buffer device, staging;
  VkDeviceSize used = 0;  // bytes the next stream copies
};

LocalGather::Staged& LocalGather::staged(int which) { return *staged_[which]; }

void LocalGather::ensureEntries(int which, VkDeviceSize bytes) {
  Staged& s = staged(which);
  bytes = std::max<VkDeviceSize>(bytes, 16);
  if (s.device && s.device.size >= bytes) return;
  const VkDeviceSize size = std::max(bytes, s.device ? s.device.size + s.device.size / 2 : bytes);
  s.device = vk::Buffer(ctx_, size, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                        vk::MemoryUse::DeviceLocal, kNames[which]);
  s.staging = vk::Buffer(ctx_, size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, vk::MemoryUse::HostVisible, kNames[which]);
}

LocalGather::LocalGather(const vk::Context& ctx, uint32_t scenePatches, uint32_t capacity,
                         const vk::BindingLimits& limits, bool halfResolvent)
    : ctx_(ctx), scenePatches_(scenePatches), capacity_(capacity), padded_(gi::paddedRows(capacity)),
      half_(halfResolvent) {
  if (scenePatches == 0 || capacity == 0 || capacity > scenePatches)
    throw Error("local GI: " + std::to_string(capacity) + " slots for a scene of " + std::to_string(scenePatches) +
                " patches");
  for (int w = 0; w < kStagedCount; ++w) staged_.push_back(std::make_unique<Staged>());
  const VkDeviceSize P = padded_;
  ensureEntries(kSlots, P * 4);
  ensureEntries(kAlbedo, P * 16);
  ensureEntries(kOutsideStart, (P + 1) * 4);
  ensureEntries(kRowStart, (P + 1) * 4);
  ensureEntries(kOutside, 16);
  ensureEntries(kRows, 16);
  const VkDeviceSize rowBytes = P * (half_ ? 2 : 4);
  for (int c = 0; c < 3; ++c) ensureEntries(kR + c, P * rowBytes);
  ensureEntries(kMembers, VkDeviceSize(scenePatches) * 4);
  ensureEntries(kScales, 3 * P * 4);
  rowChunks_ = gi::rowGroupChunks(padded_, rowBytes, limits, false, "local GI: a row of the resolvent");
  bounced_ = gi::zeroedBuffer(ctx, VkDeviceSize(scenePatches) * 16, "gi local bounced");
  e_ = gi::zeroedBuffer(ctx, P * 16, "gi local emission");
  g_ = gi::zeroedBuffer(ctx, P * 16, "gi local boundary");
  b_ = gi::zeroedBuffer(ctx, P * 16, "gi local radiosity");
  emission_ = vk::createComputePipeline(ctx, spv_gi_local_emission_comp, "gi local emission");
  gather_ = half_ ? vk::createComputePipeline(ctx, spv_gi_local_gather_half_comp, "gi local gather")
                  : vk::createComputePipeline(ctx, spv_gi_local_gather_comp, "gi local gather");
  irradiance_ = vk::createComputePipeline(ctx, spv_gi_local_irradiance_comp, "gi local irradiance");
}

LocalGather::~LocalGather() = default;

void LocalGather::checkShape(const local::LocalSnapshot& snapshot) const {
  if (snapshot.capacity != capacity_ || snapshot.patchInSlot.size() != capacity_ ||
      snapshot.rows.size() != capacity_ || snapshot.outside.size() != capacity_ || snapshot.albedo.size() != capacity_)
    throw Error("local GI: a snapshot of " + std::to_string(snapshot.capacity) + " slots for " +
                std::to_string(capacity_));
  for (int c = 0; c < 3; ++c)
    if (snapshot.resolvent[c].size() != size_t(capacity_) * capacity_)
      throw Error("local GI: a resolvent of " + std::to_string(snapshot.resolvent[c].size()) + " entries for " +
                  std::to_string(capacity_) + " slots");
}

void LocalGather::stageAsync(std::shared_ptr<const local::LocalSnapshot> snapshot) {
  if (!canStage()) throw Error("local GI: a snapshot is still being staged or waits for its copy");
  checkShape(*snapshot);
  // The buffers that grow are sized here, on the frame thread, while the GPU uses none of them.
  size_t outsideEntries = 0, rowEntries = 0;
  for (uint32_t s = 0; s < capacity_; ++s) {
    outsideEntries += snapshot->outside[s].size();
    rowEntries += snapshot->rows[s].size();
  }
  ensureEntries(kOutside, outsideEntries * 8);
  ensureEntries(kRows, rowEntries * 8);
  filling_ = std::async(std::launch::async, [this, snapshot] {
    fillStaging(*snapshot);
    return snapshot->version;
  });
}

bool LocalGather::poll() {
  if (!filling_.valid() || filling_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
  version_ = filling_.get();  // rethrows what the fill threw: the operator in use stays
  hasOperator_ = pendingCopy_ = true;
  return true;
}

void LocalGather::stage(const local::LocalSnapshot& snapshot) {
  stageAsync(std::make_shared<local::LocalSnapshot>(snapshot));
  filling_.wait();
  poll();
}

void LocalGather::fillStaging(const local::LocalSnapshot& snapshot) {
  // Everything is checked before the staging changes. Slots and albedo.
  std::vector<uint32_t> slots(padded_, kFree);
  std::vector<glm::vec4> albedo(padded_, glm::vec4(0));
  for (uint32_t s = 0; s < capacity_; ++s) {
    const int p = snapshot.patchInSlot[s];
    if (p >= int(scenePatches_)) throw Error("local GI: slot " + std::to_string(s) + " holds patch " +
                                             std::to_string(p) + " of " + std::to_string(scenePatches_));
    slots[s] = p < 0 ? kFree : uint32_t(p);
    albedo[s] = glm::vec4(snapshot.albedo[s], 0);
  }
  // The rows inside (slot, F) and outside (patch, F) the set, as CSR of uvec2.
  std::vector<uint32_t> outsideStart(padded_ + 1, 0), rowStart(padded_ + 1, 0), outside, rows;
  for (uint32_t s = 0; s < padded_; ++s) {
    if (s < capacity_) {
      for (const auto& [patch, f] : snapshot.outside[s]) {
        if (patch >= scenePatches_) throw Error("local GI: an outside row names patch " + std::to_string(patch));
        outside.push_back(patch);
        outside.push_back(std::bit_cast<uint32_t>(f));
      }
      for (const local::Coupling& c : snapshot.rows[s]) {
        rows.push_back(c.slot);
        rows.push_back(std::bit_cast<uint32_t>(c.value));
      }
    }
    outsideStart[s + 1] = uint32_t(outside.size() / 2);
    rowStart[s + 1] = uint32_t(rows.size() / 2);
  }
  auto write = [&](int which, const void* data, VkDeviceSize bytes) {
    Staged& st = staged(which);
    std::memcpy(st.staging.mapped, data, bytes);  // sized by stageAsync
    st.used = std::max<VkDeviceSize>(bytes, 4);
  };
  write(kSlots, slots.data(), slots.size() * 4);
  write(kAlbedo, albedo.data(), albedo.size() * 16);
  write(kOutsideStart, outsideStart.data(), outsideStart.size() * 4);
  write(kOutside, outside.data(), outside.size() * 4);
  write(kRowStart, rowStart.data(), rowStart.size() * 4);
  write(kRows, rows.data(), rows.size() * 4);
  std::vector<uint32_t> members(scenePatches_, 0);
  for (uint32_t p : slots)
    if (p != kFree) members[p] = 1;
  write(kMembers, members.data(), members.size() * 4);
  // R per channel, rows padded to padded_ entries (the padding stays zero): fp32, or R - I in
  // halves with a scale per row.
  std::vector<float> scales(3 * size_t(padded_), 1.0f);
  for (int c = 0; c < 3; ++c) {
    const std::vector<float>& r = snapshot.resolvent[c];
    Staged& st = staged(kR + c);
    st.used = VkDeviceSize(padded_) * padded_ * (half_ ? 2 : 4);
    std::memset(st.staging.mapped, 0, st.used);
    for (uint32_t i = 0; i < capacity_; ++i) {
      const float* row = r.data() + size_t(i) * capacity_;
      if (half_)
        scales[size_t(c) * padded_ + i] =
            packRow(row, i, capacity_, padded_, static_cast<uint16_t*>(st.staging.mapped) + size_t(i) * padded_);
      else
        std::memcpy(static_cast<float*>(st.staging.mapped) + size_t(i) * padded_, row, size_t(capacity_) * 4);
    }
  }
  write(kScales, scales.data(), scales.size() * 4);
}

VkDeviceSize LocalGather::bytes() const {
  VkDeviceSize total = gi::bytesOf({&bounced_, &e_, &g_, &b_});
  for (const auto& s : staged_) total += s->device.size;
  return total;
}

std::vector<glm::vec3> LocalGather::readBounced() const { return gi::readVec3(bounced_, scenePatches_); }

LocalGather::Outputs LocalGather::addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h, bool boundary) {
  if (!hasOperator()) return {h, {}, {}};  // nothing streamed yet: H stays as it is
  fg::BufferHandle dev[kStagedCount];
  for (int w = 0; w < kStagedCount; ++w) dev[w] = gi::import(graph, kNames[w], staged(w).device);
  if (pendingCopy_) {
    struct Stream {
      fg::BufferHandle src[kStagedCount], dst[kStagedCount];
    };
    fg::BufferHandle staging[kStagedCount];
    for (int w = 0; w < kStagedCount; ++w)
      staging[w] = gi::import(graph, (std::string(kNames[w]) + " staging").c_str(), staged(w).staging);
    const auto& stream = graph.addPass<Stream>(
        "gi local stream",
        [&](fg::PassBuilder& b, Stream& d) {
          for (int w = 0; w < kStagedCount; ++w) {
            d.src[w] = b.read(staging[w], fg::Access::TransferSrc);
            d.dst[w] = b.write(dev[w], fg::Access::TransferDst);
          }
        },
        [this](const Stream& d, fg::PassContext& pc) {
          for (int w = 0; w < kStagedCount; ++w) {
            const VkBufferCopy region{0, 0, staged(w).used};
            vkCmdCopyBuffer(pc.cmd, pc.buffer(d.src[w]), pc.buffer(d.dst[w]), 1, &region);
          }
        });
    for (int w = 0; w < kStagedCount; ++w) dev[w] = stream.dst[w];
    pendingCopy_ = false;
  }
  const fg::Access R = fg::Access::StorageReadCompute;
  const fg::BufferHandle bounced = gi::import(graph, "gi local bounced", bounced_);
  const fg::BufferHandle e = gi::import(graph, "gi local emission", e_), g = gi::import(graph, "gi local boundary", g_),
                         radiosity = gi::import(graph, "gi local radiosity", b_);
  struct Emission {
    fg::BufferHandle slots, albedo, outsideStart, outside, b0, bounced, e, g;
  };
  const auto& emission = graph.addPass<Emission>(
      "gi local emission",
      [&](fg::PassBuilder& b, Emission& d) {
        d.slots = b.read(dev[kSlots], R);
        d.albedo = b.read(dev[kAlbedo], R);
        d.outsideStart = b.read(dev[kOutsideStart], R);
        d.outside = b.read(dev[kOutside], R);
        d.b0 = b.read(b0, R);
        d.bounced = b.read(bounced, R);
        d.e = b.write(e, fg::Access::StorageWriteCompute);
        d.g = b.write(g, fg::Access::StorageWriteCompute);
      },
      [this, boundary](const Emission& d, fg::PassContext& pc) {
        vk::DescriptorWrites w;
        gi::storageBuffers(w, 0, {pc.buffer(d.slots), pc.buffer(d.albedo), pc.buffer(d.outsideStart),
                                  pc.buffer(d.outside), pc.buffer(d.b0), pc.buffer(d.bounced), pc.buffer(d.e),
                                  pc.buffer(d.g)});
        gpu::GiPush push{};
        push.counts = glm::uvec4(padded_, boundary ? 1u : 0u, 0, 0);
        gi::dispatch(ctx_, pc.cmd, emission_, w, push, gi::groups(padded_));
      });
  struct Gather {
    fg::BufferHandle r[3], scales, e, b;
  };
  const auto& gather = graph.addPass<Gather>(
      "gi local gather",
      [&](fg::PassBuilder& b, Gather& d) {
        for (int c = 0; c < 3; ++c) d.r[c] = b.read(dev[kR + c], R);
        if (half_) d.scales = b.read(dev[kScales], R);
        d.e = b.read(emission.e, R);
        d.b = b.write(radiosity, fg::Access::StorageWriteCompute);
      },
      [this](const Gather& d, fg::PassContext& pc) {
        const VkDescriptorType S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        for (const vk::UnitChunk& c : rowChunks_) {
          const vk::BindingWindow& window = c.windows[0];
          const gi::RowRange rows = gi::chunkRows(c, gi::kGroup, padded_);
          vk::DescriptorWrites w;
          for (uint32_t k = 0; k < 3; ++k) w.buffer(k, S, pc.buffer(d.r[k]), window.offset, window.range);
          if (half_) gi::storageBuffers(w, 3, {pc.buffer(d.scales), pc.buffer(d.e), pc.buffer(d.b)});
          else gi::storageBuffers(w, 3, {pc.buffer(d.e), pc.buffer(d.b)});
          gpu::GiPush push{};
          push.counts = glm::uvec4(padded_, rows.first, padded_, 0);
          gi::dispatch(ctx_, pc.cmd, gather_, w, push, gi::groups(rows.count));
        }
      });
  struct Irradiance {
    fg::BufferHandle slots, rowStart, rows, b, g, b0, h, bounced;
  };
  const auto& irr = graph.addPass<Irradiance>(
      "gi local irradiance",
      [&](fg::PassBuilder& b, Irradiance& d) {
        d.slots = b.read(dev[kSlots], R);
        d.rowStart = b.read(dev[kRowStart], R);
        d.rows = b.read(dev[kRows], R);
        d.b = b.read(gather.b, R);
        d.g = b.read(emission.g, R);
        d.b0 = b.read(b0, R);
        d.h = b.write(h, fg::Access::StorageReadWriteCompute);  // outside patches keep theirs
        d.bounced = b.write(emission.bounced, fg::Access::StorageReadWriteCompute);
      },
      [this](const Irradiance& d, fg::PassContext& pc) {
        vk::DescriptorWrites w;
        gi::storageBuffers(w, 0, {pc.buffer(d.slots), pc.buffer(d.rowStart), pc.buffer(d.rows), pc.buffer(d.b),
                                  pc.buffer(d.g), pc.buffer(d.b0), pc.buffer(d.h), pc.buffer(d.bounced)});
        gpu::GiPush push{};
        push.counts = glm::uvec4(padded_, 0, 0, 0);
        gi::dispatch(ctx_, pc.cmd, irradiance_, w, push, gi::groups(padded_));
      });
  return {irr.h, irr.bounced, dev[kMembers]};
}

}  // namespace bounce::passes
