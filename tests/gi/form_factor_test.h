#pragma once
// What the form-factor tests share (tests/gi/gi_form_factor*.cpp): scenes and patch sets built by
// hand from quad grids (independent of buildPatches), F's entries and shape, ray options.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/bake/form_factors.h"

namespace bounce::bake {

// A scene and patch set assembled from quad grids; one patch per grid cell (two triangles).
struct Builder {
  scene::Scene scene;
  PatchSet patches;

  Builder() {
    scene.materials.push_back(scene::Material{.name = "opaque"});
  }

  uint32_t addMaterial(const scene::Material& m) {
    scene.materials.push_back(m);
    return uint32_t(scene.materials.size() - 1);
  }

  // n x n cells over o + a U + b V (a, b in [0,1]); front side along cross(U, V), or the other
  // way when flip. Vertex coordinates are o + U (i/n) + V (j/n) with U and V along axes and
  // non-negative, so faces that meet compute bit-identical edge vertices (a watertight mesh).
  // cellPatches: one patch per cell; otherwise the whole grid is one patch.
  void quadGrid(glm::vec3 o, glm::vec3 U, glm::vec3 V, int n, bool flip, uint32_t material = 0,
                bool cellPatches = true, glm::vec2 uvScale = {1, 1}) {
    uint32_t base = uint32_t(scene.vertices.size());
    glm::vec3 normal = glm::normalize(glm::cross(U, V)) * (flip ? -1.0f : 1.0f);
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        float a = float(i) / float(n), b = float(j) / float(n);
        scene.vertices.push_back({o + U * a + V * b, normal, glm::vec2(a, b) * uvScale});
      }
    scene::Primitive prim;
    prim.firstIndex = uint32_t(scene.indices.size());
    prim.material = material;
    prim.name = "grid" + std::to_string(scene.primitives.size());
    uint32_t gridPatch = uint32_t(patches.patches.size());
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        uint32_t v00 = base + j * (n + 1) + i, v10 = v00 + 1, v01 = v00 + (n + 1), v11 = v01 + 1;
        uint32_t tri[2][3] = {{v00, v10, v11}, {v00, v11, v01}};
        if (cellPatches || (i == 0 && j == 0)) {
          Patch p;
          p.firstTriangle = uint32_t(patches.triangles.size());
          p.material = material;
          patches.patches.push_back(p);
        }
        uint32_t patch = cellPatches ? uint32_t(patches.patches.size() - 1) : gridPatch;
        for (auto& t : tri) {
          if (flip) std::swap(t[1], t[2]);
          uint32_t index = uint32_t(scene.indices.size() / 3);
          scene.indices.insert(scene.indices.end(), {t[0], t[1], t[2]});
          patches.triangles.push_back(index);
          patches.trianglePatch.push_back(patch);
          patches.patches[patch].triangleCount++;
        }
      }
    prim.indexCount = uint32_t(scene.indices.size()) - prim.firstIndex;
    scene.primitives.push_back(prim);
  }

  // Area, centre, normal and albedo from the triangles; the patch size from the mean area.
  void finish() {
    double total = 0;
    for (Patch& p : patches.patches) {
      double area = 0;
      glm::dvec3 centre(0), normal(0);
      for (uint32_t k = 0; k < p.triangleCount; ++k) {
        const uint32_t* t = &scene.indices[3 * size_t(patches.triangles[p.firstTriangle + k])];
        glm::dvec3 a = scene.vertices[t[0]].position, b = scene.vertices[t[1]].position,
                   c = scene.vertices[t[2]].position;
        glm::dvec3 cr = glm::cross(b - a, c - a);
        double ta = 0.5 * glm::length(cr);
        area += ta;
        centre += ta * (a + b + c) / 3.0;
        normal += 0.5 * cr;
      }
      p.area = float(area);
      p.centre = glm::vec3(centre / area);
      p.normal = glm::vec3(glm::normalize(normal));
      p.albedo = glm::vec3(0.5f);
      total += area;
    }
    patches.patchSize = float(std::sqrt(total / double(patches.patches.size())));
    for (const scene::Vertex& v : scene.vertices) scene.bounds.extend(v.position);
  }
};

// The inside of the cube [0,s]^3, each face cut into n x n patches, normals pointing in.
// Patch order: faces -x, +x, -y, +y, -z, +z, n*n each.
inline Builder insideCube(int n, float s = 1) {
  Builder b;
  glm::vec3 X(s, 0, 0), Y(0, s, 0), Z(0, 0, s), O(0);
  b.quadGrid(O, Y, Z, n, false);  // x = 0, normal +x (Y x Z = +X)
  b.quadGrid(X, Y, Z, n, true);   // x = s, normal -x
  b.quadGrid(O, Z, X, n, false);  // y = 0, normal +y
  b.quadGrid(Y, Z, X, n, true);   // y = s, normal -y
  b.quadGrid(O, X, Y, n, false);  // z = 0, normal +z
  b.quadGrid(Z, X, Y, n, true);   // z = s, normal -z
  b.finish();
  return b;
}

inline float at(const SparseMatrix& F, uint32_t i, uint32_t j) {
  for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k)
    if (F.column[k] == j) return F.value[k];
  return 0;
}

inline void expectWellFormed(const SparseMatrix& F, uint32_t n) {
  ASSERT_EQ(F.rows, n);
  ASSERT_EQ(F.cols, n);
  ASSERT_EQ(F.rowStart.size(), size_t(n) + 1);
  ASSERT_EQ(F.rowStart.back(), F.value.size());
  ASSERT_EQ(F.column.size(), F.value.size());
  for (uint32_t i = 0; i < n; ++i)
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) {
      ASSERT_LT(F.column[k], n);
      if (k > F.rowStart[i]) {
        ASSERT_GT(F.column[k], F.column[k - 1]) << "row " << i;
      }
      ASSERT_TRUE(std::isfinite(F.value[k]));
      ASSERT_GT(F.value[k], 0.0f);
      ASSERT_LE(F.value[k], 1.0f);
    }
}

inline FormFactorOptions withRays(uint32_t rays, uint32_t seed = 1, unsigned jobs = 0) {
  FormFactorOptions o;
  o.raysPerPatch = rays;
  o.seed = seed;
  o.jobs = jobs;
  return o;
}

// Howell's catalogue (C-11 and C-14) for unit squares: parallel, directly opposed at distance 1;
// perpendicular with a common edge.
inline constexpr double kOpposite = 0.19982, kAdjacent = 0.20004;

// 4 sigma of a binomial estimate of p from R rays (stratification only makes the error smaller).
inline double fourSigma(double p, uint32_t R) { return 4 * std::sqrt(p * (1 - p) / R); }

// Patch 0: the unit square at z = 0 facing +z; patch 1: the unit square at z = 1 facing -z;
// then whatever the caller adds (patch 2 onwards).
inline Builder facingSquares() {
  Builder b;
  b.quadGrid({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 1, false);
  b.quadGrid({0, 0, 1}, {1, 0, 0}, {0, 1, 0}, 1, true);
  return b;
}

}  // namespace bounce::bake
