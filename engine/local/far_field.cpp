#include "engine/local/far_field.h"

#include <algorithm>
#include <string>

#include "engine/error.h"

namespace bounce::local {

FarField buildFarField(uint32_t patches, const RowSource& rows, uint32_t clusterSize) {
  if (clusterSize == 0) throw Error("far field: clusters of 0 patches");
  FarField far;
  far.clusterSize = clusterSize;
  far.clusters = (patches + clusterSize - 1) / clusterSize;
  far.rowStart.assign(size_t(patches) + 1, 0);
  std::vector<float> sum(far.clusters, 0.0f);
  std::vector<uint32_t> touched;
  for (uint32_t j = 0; j < patches; ++j) {
    const RowView row = rows(j);
    for (size_t m = 0; m < row.columns.size(); ++m) {
      const uint32_t k = row.columns[m];
      if (k >= patches)
        throw Error("far field: the row of patch " + std::to_string(j) + " names patch " + std::to_string(k) + " of " +
                    std::to_string(patches));
      const uint32_t c = k / clusterSize;
      if (sum[c] == 0.0f) touched.push_back(c);
      sum[c] += row.values[m];
    }
    std::sort(touched.begin(), touched.end());
    for (uint32_t c : touched) {
      far.cluster.push_back(c);
      far.value.push_back(sum[c]);
      sum[c] = 0.0f;
    }
    touched.clear();
    far.rowStart[j + 1] = uint32_t(far.cluster.size());
  }
  return far;
}

std::vector<glm::dvec3> farIrradiance(const FarField& far, const std::vector<float>& area,
                                      const std::vector<glm::vec3>& radiosity) {
  const size_t n = far.rowStart.size() - 1;
  if (area.size() != n || radiosity.size() != n)
    throw Error("far field: areas and radiosity of " + std::to_string(area.size()) + " / " +
                std::to_string(radiosity.size()) + " patches for " + std::to_string(n));
  std::vector<glm::dvec3> bc(far.clusters, glm::dvec3(0));
  std::vector<double> ac(far.clusters, 0.0);
  for (size_t k = 0; k < n; ++k) {
    bc[k / far.clusterSize] += double(area[k]) * glm::dvec3(radiosity[k]);
    ac[k / far.clusterSize] += area[k];
  }
  for (uint32_t c = 0; c < far.clusters; ++c)
    if (ac[c] > 0) bc[c] /= ac[c];
  std::vector<glm::dvec3> h(n, glm::dvec3(0));
  for (size_t j = 0; j < n; ++j)
    for (uint32_t e = far.rowStart[j]; e < far.rowStart[j + 1]; ++e) h[j] += double(far.value[e]) * bc[far.cluster[e]];
  return h;
}

std::vector<glm::dvec3> farBounces(const FarField& far, const std::vector<float>& area,
                                   const std::vector<glm::vec3>& albedo, const std::vector<glm::vec3>& b0,
                                   const std::vector<uint8_t>& member, std::vector<glm::vec3>& bounced,
                                   uint32_t bounces) {
  const size_t n = b0.size();
  std::vector<glm::dvec3> h;
  for (uint32_t k = 0; k < bounces; ++k) {
    std::vector<glm::vec3> radiosity(n);
    for (size_t j = 0; j < n; ++j) radiosity[j] = b0[j] + bounced[j];
    h = farIrradiance(far, area, radiosity);
    for (size_t j = 0; j < n; ++j)
      if (!member[j]) bounced[j] = glm::vec3(glm::dvec3(albedo[j]) * h[j]);
  }
  return h;
}

}  // namespace bounce::local
