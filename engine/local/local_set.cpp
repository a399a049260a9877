#include "engine/local/local_set.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "engine/error.h"

namespace bounce::local {
namespace {

bool validWeight(float w) { return std::isfinite(w) && w >= 0.0f; }

}  // namespace

LocalSet::LocalSet(std::vector<PatchSite> sites, const LocalSetOptions& options)
    : sites_(std::move(sites)), options_(options) {
  const size_t n = sites_.size();
  if (n == 0) throw Error("local set: the scene has no patches");
  if (options_.budget == 0 || options_.budget > n)
    throw Error("local set: a budget of " + std::to_string(options_.budget) + " patches for a scene of " +
                std::to_string(n) + " (use 1.." + std::to_string(n) + ")");
  if (options_.maxSwaps == 0) throw Error("local set: maxSwaps of 0 (the set could never change)");
  if (!validWeight(options_.hysteresis) || !validWeight(options_.viewWeight) || !validWeight(options_.lightWeight) ||
      !validWeight(options_.patchSize))
    throw Error("local set: hysteresis and weights must be finite and >= 0");
  if (options_.patchSize == 0) {
    double sum = 0;
    for (const PatchSite& s : sites_) sum += std::sqrt(std::max(s.area, 0.0f));
    options_.patchSize = float(sum / double(n));
  }
  member_.assign(n, 0);
}

std::vector<float> LocalSet::scores(const Viewer& viewer, std::span<const float> light) const {
  const size_t n = sites_.size();
  if (!light.empty() && light.size() != n)
    throw Error("local set: light for " + std::to_string(light.size()) + " patches, the scene has " +
                std::to_string(n));
  double meanLight = 0;
  for (float l : light) meanLight += std::max(l, 0.0f);
  meanLight = light.empty() ? 0 : meanLight / double(n);
  const glm::vec3 forward = glm::length(viewer.forward) > 0 ? glm::normalize(viewer.forward) : glm::vec3(0);
  const float soft = 4.0f * options_.patchSize * options_.patchSize;
  std::vector<float> score(n);
  for (size_t i = 0; i < n; ++i) {
    const glm::vec3 d = sites_[i].centre - viewer.position;
    const float d2 = glm::dot(d, d);
    float s = sites_[i].area / (d2 + soft);
    if (d2 > 0) s *= 1.0f + options_.viewWeight * std::max(0.0f, glm::dot(forward, d) / std::sqrt(d2));
    if (meanLight > 0) s *= 1.0f + options_.lightWeight * float(std::max(light[i], 0.0f) / meanLight);
    score[i] = std::isfinite(s) ? s : 0.0f;
  }
  return score;
}

SetChange LocalSet::update(const Viewer& viewer, std::span<const float> light) {
  std::vector<float> score = scores(viewer, light);
  const float bonus = 1.0f + options_.hysteresis;
  for (uint32_t m : members_) score[m] *= bonus;
  // The budget best patches (ties: the lower index), then who of them is outside and who of
  // the members is not among them.
  std::vector<uint32_t> order(score.size());
  std::iota(order.begin(), order.end(), 0u);
  auto better = [&](uint32_t a, uint32_t b) { return score[a] > score[b] || (score[a] == score[b] && a < b); };
  const uint32_t budget = options_.budget;
  std::nth_element(order.begin(), order.begin() + (budget - 1), order.end(), better);
  std::vector<uint32_t> in, out;
  std::vector<uint8_t> wanted(score.size(), 0);
  for (uint32_t k = 0; k < budget; ++k) {
    wanted[order[k]] = 1;
    if (!member_[order[k]]) in.push_back(order[k]);
  }
  for (uint32_t m : members_)
    if (!wanted[m]) out.push_back(m);
  std::sort(in.begin(), in.end(), better);                                          // best first
  std::sort(out.begin(), out.end(), [&](uint32_t a, uint32_t b) { return better(b, a); });  // weakest first
  SetChange change;
  const size_t entering = std::min<size_t>(options_.maxSwaps, in.size());
  const size_t leaving = std::min(out.size(), size_t(std::max<int64_t>(0, int64_t(members_.size() + entering) - budget)));
  change.entering.assign(in.begin(), in.begin() + entering);
  change.leaving.assign(out.begin(), out.begin() + leaving);
  std::sort(change.entering.begin(), change.entering.end());
  std::sort(change.leaving.begin(), change.leaving.end());
  for (uint32_t p : change.leaving) member_[p] = 0;
  for (uint32_t p : change.entering) member_[p] = 1;
  members_.clear();
  for (uint32_t i = 0; i < member_.size(); ++i)
    if (member_[i]) members_.push_back(i);
  return change;
}

}  // namespace bounce::local
