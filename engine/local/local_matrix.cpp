#include "engine/local/local_matrix.h"

#include <algorithm>
#include <string>

#include "engine/error.h"

namespace bounce::local {

LocalMatrix::LocalMatrix(std::vector<glm::vec3> albedo, uint32_t capacity, RowSource rows)
    : albedo_(std::move(albedo)), rows_(std::move(rows)), op_(capacity) {
  const size_t n = albedo_.size();
  if (capacity > n)
    throw Error("local matrix: a capacity of " + std::to_string(capacity) + " slots for a scene of " +
                std::to_string(n) + " patches");
  slot_.assign(n, -1);
  patchIn_.assign(capacity, -1);
  incoming_.resize(n);
  bounced_.assign(n, glm::vec3(0));
  lastB_.assign(capacity, glm::dvec3(0));
  lastB0_.assign(capacity, glm::dvec3(0));
}

void LocalMatrix::apply(const SetChange& change) {
  const uint32_t n = patchCount();
  std::vector<uint8_t> leaving(n, 0);
  std::vector<int> enteringSlot(n, -2);  // -1: entering, slot not yet chosen
  for (uint32_t p : change.leaving) {
    if (p >= n || slot_[p] < 0 || leaving[p])
      throw Error("local matrix: patch " + std::to_string(p) + " cannot leave: it is not in the set (or given twice)");
    leaving[p] = 1;
  }
  for (uint32_t p : change.entering) {
    if (p >= n || slot_[p] >= 0 || enteringSlot[p] != -2)
      throw Error("local matrix: patch " + std::to_string(p) + " cannot enter: it is in the set already (or given "
                  "twice, or beyond the scene's " + std::to_string(n) + " patches)");
    enteringSlot[p] = -1;
  }
  if (size() - change.leaving.size() + change.entering.size() > op_.capacity())
    throw Error("local matrix: " + std::to_string(size() - change.leaving.size() + change.entering.size()) +
                " patches would exceed the " + std::to_string(op_.capacity()) + " slots");

  // Leaving: their last bounced light (radiosity less B0) stays with them; out of the reverse
  // index.
  std::vector<uint32_t> freed;
  for (uint32_t p : change.leaving) {
    const uint32_t s = uint32_t(slot_[p]);
    bounced_[p] = glm::vec3(glm::max(lastB_[s] - lastB0_[s], glm::dvec3(0)));
    freed.push_back(s);
    const RowView row = rows_(p);
    for (uint32_t j : row.columns) std::erase_if(incoming_[j], [s](const Coupling& e) { return e.slot == s; });
  }
  op_.remove(freed);
  for (uint32_t p : change.leaving) {
    patchIn_[slot_[p]] = -1;
    lastB_[slot_[p]] = lastB0_[slot_[p]] = glm::dvec3(0);
    slot_[p] = -1;
  }

  // Entering: the lowest free slots; rows toward members and entering patches, columns from
  // the members' rows.
  std::vector<int> newSlot(change.entering.size());
  uint32_t next = 0;
  for (size_t k = 0; k < change.entering.size(); ++k) {
    while (patchIn_[next] >= 0) ++next;
    newSlot[k] = enteringSlot[change.entering[k]] = int(next);
    patchIn_[next] = int(change.entering[k]);  // reserved; slot_ is set once the operator has them
    ++next;
  }
  auto slotAfter = [&](uint32_t j) { return slot_[j] >= 0 ? slot_[j] : std::max(enteringSlot[j], -1); };
  std::vector<EnteringPatch> in(change.entering.size());
  for (size_t k = 0; k < change.entering.size(); ++k) {
    const uint32_t p = change.entering[k];
    EnteringPatch& e = in[k];
    e.slot = uint32_t(newSlot[k]);
    e.albedo = albedo_[p];
    const RowView row = rows_(p);
    for (size_t m = 0; m < row.columns.size(); ++m)
      if (const int s = slotAfter(row.columns[m]); s >= 0) e.row.push_back({uint32_t(s), row.values[m]});
    e.column = incoming_[p];
  }
  try {
    op_.add(in);
  } catch (...) {
    for (int s : newSlot) patchIn_[s] = -1;
    throw;
  }
  for (size_t k = 0; k < change.entering.size(); ++k) {
    const uint32_t p = change.entering[k];
    slot_[p] = newSlot[k];
    const RowView row = rows_(p);
    for (size_t m = 0; m < row.columns.size(); ++m)
      incoming_[row.columns[m]].push_back({uint32_t(newSlot[k]), row.values[m]});
  }
}

std::vector<std::pair<uint32_t, float>> LocalMatrix::outsideRow(uint32_t slot) const {
  std::vector<std::pair<uint32_t, float>> out;
  if (slot >= patchIn_.size() || patchIn_[slot] < 0) return out;
  const RowView row = rows_(uint32_t(patchIn_[slot]));
  for (size_t m = 0; m < row.columns.size(); ++m)
    if (slot_[row.columns[m]] < 0) out.push_back({row.columns[m], row.values[m]});
  return out;
}

std::vector<glm::dvec3> LocalMatrix::irradiance(std::span<const glm::vec3> b0, bool boundary) {
  const uint32_t n = patchCount(), C = op_.capacity();
  if (b0.size() != n)
    throw Error("local matrix: B0 of " + std::to_string(b0.size()) + " patches, the scene has " + std::to_string(n));
  // g: the light from outside, per slot; e = B0 + rho g, the set's primary radiosity.
  std::vector<glm::dvec3> g(C, glm::dvec3(0)), e(C, glm::dvec3(0));
  for (uint32_t s = 0; s < C; ++s) {
    if (patchIn_[s] < 0) continue;
    const uint32_t i = uint32_t(patchIn_[s]);
    if (boundary) {
      const RowView row = rows_(i);
      for (size_t m = 0; m < row.columns.size(); ++m) {
        const uint32_t j = row.columns[m];
        if (slot_[j] < 0) g[s] += double(row.values[m]) * (glm::dvec3(b0[j]) + glm::dvec3(bounced_[j]));
      }
    }
    lastB0_[s] = glm::dvec3(b0[i]);
    e[s] = lastB0_[s] + glm::dvec3(albedo_[i]) * g[s];
  }
  lastB_ = op_.radiosity(e);
  std::vector<glm::dvec3> h(n, glm::dvec3(0));
  for (uint32_t s = 0; s < C; ++s) {
    if (patchIn_[s] < 0) continue;
    glm::dvec3 sum = g[s];
    for (const Coupling& c : op_.row(s)) sum += double(c.value) * lastB_[c.slot];
    h[patchIn_[s]] = sum;
  }
  return h;
}

}  // namespace bounce::local
