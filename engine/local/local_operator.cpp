#include "engine/local/local_operator.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <cblas.h>
#include <lapacke.h>

#include "engine/error.h"

namespace bounce::local {
namespace {

constexpr uint32_t kMaxCapacity = 16384;

using Matrix = std::vector<double>;  // row-major

// In place: a (n x n) becomes its inverse. False if it is singular.
bool invert(Matrix& a, int n) {
  std::vector<lapack_int> pivot(n);
  if (LAPACKE_dgetrf(LAPACK_ROW_MAJOR, n, n, a.data(), n, pivot.data()) != 0) return false;
  if (LAPACKE_dgetri(LAPACK_ROW_MAJOR, n, a.data(), n, pivot.data()) != 0) return false;
  for (double v : a)
    if (!std::isfinite(v)) return false;
  return true;
}

// c = alpha a b + beta c, row-major: a is m x k, b is k x n.
void gemm(int m, int n, int k, double alpha, const double* a, const double* b, double beta, double* c) {
  cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, m, n, k, alpha, a, k, b, n, beta, c, n);
}

// Slot -> its index among `slots`, or -1.
std::vector<int> indexOf(const std::vector<uint32_t>& slots, uint32_t capacity) {
  std::vector<int> index(capacity, -1);
  for (size_t j = 0; j < slots.size(); ++j) index[slots[j]] = int(j);
  return index;
}

bool validValue(float v) { return std::isfinite(v) && v >= 0.0f; }

}  // namespace

LocalOperator::LocalOperator(uint32_t capacity) : capacity_(capacity) {
  if (capacity == 0 || capacity > kMaxCapacity)
    throw Error("local operator: a capacity of " + std::to_string(capacity) + " slots (use 1.." +
                std::to_string(kMaxCapacity) + ")");
  for (Matrix& r : r_) {
    r.assign(size_t(capacity) * capacity, 0.0);
    for (uint32_t i = 0; i < capacity; ++i) r[size_t(i) * capacity + i] = 1.0;
  }
  rows_.resize(capacity);
  albedo_.assign(capacity, glm::vec3(0));
  occupied_.assign(capacity, 0);
}

void LocalOperator::checkEntering(const std::vector<EnteringPatch>& patches) const {
  std::vector<uint8_t> entering(capacity_, 0);
  for (const EnteringPatch& p : patches) {
    if (p.slot >= capacity_) throw Error("local operator: slot " + std::to_string(p.slot) + " of " +
                                         std::to_string(capacity_));
    if (occupied_[p.slot] || entering[p.slot])
      throw Error("local operator: slot " + std::to_string(p.slot) + " is taken");
    entering[p.slot] = 1;
    for (int c = 0; c < 3; ++c)
      if (!(p.albedo[c] >= 0.0f && p.albedo[c] < 1.0f))
        throw Error("local operator: the albedo of slot " + std::to_string(p.slot) + " is outside [0, 1)");
  }
  for (const EnteringPatch& p : patches) {
    for (const Coupling& e : p.row)
      if (e.slot >= capacity_ || !(occupied_[e.slot] || entering[e.slot]) || !validValue(e.value))
        throw Error("local operator: the row of slot " + std::to_string(p.slot) + " couples to slot " +
                    std::to_string(e.slot) + ", which is free, or with an invalid value");
    for (const Coupling& e : p.column)
      if (e.slot >= capacity_ || !occupied_[e.slot] || !validValue(e.value))
        throw Error("local operator: the column of slot " + std::to_string(p.slot) + " couples from slot " +
                    std::to_string(e.slot) + ", which is not occupied, or with an invalid value");
  }
}

void LocalOperator::add(const std::vector<EnteringPatch>& patches) {
  if (patches.empty()) return;
  checkEntering(patches);
  const int C = int(capacity_), k = int(patches.size());
  std::vector<uint32_t> slots;
  for (const EnteringPatch& p : patches) slots.push_back(p.slot);
  const std::vector<int> entering = indexOf(slots, capacity_);
  // Per channel: U = R X_AP, V = X_PA R and the k x k Schur complement S, checked for every
  // channel before R changes. The couplings go dense into X_AP and X_PA: BLAS on the dense
  // products beat sparse gathers at the densities of a local set (measured at 4096 slots and
  // 256 entries per row: the same time, with simpler code).
  struct Update {
    Matrix u, v, s;  // C x k, k x C, k x k (S^-1 once inverted)
  };
  Update up[3];
  for (int c = 0; c < 3; ++c) {
    Update& d = up[c];
    Matrix xc(size_t(C) * k, 0.0), xr(size_t(k) * C, 0.0);
    d.s.assign(size_t(k) * k, 0.0);
    for (int j = 0; j < k; ++j) {
      const EnteringPatch& p = patches[j];
      for (const Coupling& e : p.column) xc[size_t(e.slot) * k + j] += double(albedo_[e.slot][c]) * e.value;
      for (const Coupling& e : p.row) {
        const double x = double(p.albedo[c]) * e.value;
        if (entering[e.slot] >= 0) d.s[size_t(j) * k + entering[e.slot]] -= x;  // -X_PP
        else xr[size_t(j) * C + e.slot] += x;
      }
      d.s[size_t(j) * k + j] += 1.0;
    }
    d.u.resize(size_t(C) * k);
    d.v.resize(size_t(k) * C);
    gemm(C, k, C, 1.0, r_[c].data(), xc.data(), 0.0, d.u.data());  // U = R X_AP
    gemm(k, C, C, 1.0, xr.data(), r_[c].data(), 0.0, d.v.data());  // V = X_PA R
    gemm(k, k, C, -1.0, xr.data(), d.u.data(), 1.0, d.s.data());   // S = I - X_PP - X_PA R X_AP
    if (!invert(d.s, k))
      throw Error("local operator: I - X is singular once slots are added (a closed set of albedo 1?)");
  }
  for (int c = 0; c < 3; ++c) {
    Update& d = up[c];
    Matrix& r = r_[c];
    Matrix w(size_t(k) * C), z(size_t(C) * k);
    gemm(k, C, k, 1.0, d.s.data(), d.v.data(), 0.0, w.data());  // W = S^-1 V: R_PA
    gemm(C, k, k, 1.0, d.u.data(), d.s.data(), 0.0, z.data());  // Z = U S^-1: R_AP
    // U's entering rows and V's entering columns are zero (R is identity there), so the
    // rank-k update leaves P's rows and columns as they were; they are set below.
    gemm(C, C, k, 1.0, d.u.data(), w.data(), 1.0, r.data());
    for (int j = 0; j < k; ++j)
      for (int i = 0; i < C; ++i) {
        r[size_t(i) * C + slots[j]] = z[size_t(i) * k + j];
        r[size_t(slots[j]) * C + i] = w[size_t(j) * C + i];
      }
    for (int j = 0; j < k; ++j)  // after the rows and columns, which hold zeros there
      for (int m = 0; m < k; ++m) r[size_t(slots[j]) * C + slots[m]] = d.s[size_t(j) * k + m];
  }
  for (const EnteringPatch& p : patches) {
    rows_[p.slot] = p.row;
    albedo_[p.slot] = p.albedo;
    occupied_[p.slot] = 1;
    for (const Coupling& e : p.column) rows_[e.slot].push_back({p.slot, e.value});
  }
  size_ += uint32_t(k);
}

void LocalOperator::remove(const std::vector<uint32_t>& slots) {
  if (slots.empty()) return;
  std::vector<uint8_t> leaving(capacity_, 0);
  for (uint32_t s : slots) {
    if (s >= capacity_ || !occupied_[s] || leaving[s])
      throw Error("local operator: slot " + std::to_string(s) + " is not occupied (or given twice)");
    leaving[s] = 1;
  }
  const int C = int(capacity_), k = int(slots.size());
  // R_PP^-1 of every channel first, so that a failure changes nothing.
  Matrix rpp[3];
  for (int c = 0; c < 3; ++c) {
    rpp[c].resize(size_t(k) * k);
    for (int j = 0; j < k; ++j)
      for (int m = 0; m < k; ++m) rpp[c][size_t(j) * k + m] = r_[c][size_t(slots[j]) * C + slots[m]];
    if (!invert(rpp[c], k)) throw Error("local operator: the leaving slots' block of R is singular");
  }
  for (int c = 0; c < 3; ++c) {
    Matrix& r = r_[c];
    Matrix rpa(size_t(k) * C), rap(size_t(C) * k);
    for (int j = 0; j < k; ++j) {
      std::copy_n(r.data() + size_t(slots[j]) * C, C, rpa.data() + size_t(j) * C);
      for (int i = 0; i < C; ++i) rap[size_t(i) * k + j] = r[size_t(i) * C + slots[j]];
    }
    Matrix y(size_t(k) * C);
    gemm(k, C, k, 1.0, rpp[c].data(), rpa.data(), 0.0, y.data());  // R_PP^-1 R_PA
    gemm(C, C, k, -1.0, rap.data(), y.data(), 1.0, r.data());       // R_AA -= R_AP R_PP^-1 R_PA
    for (uint32_t p : slots)
      for (int i = 0; i < C; ++i) r[size_t(p) * C + i] = r[size_t(i) * C + p] = i == int(p) ? 1.0 : 0.0;
  }
  for (uint32_t p : slots) {
    rows_[p].clear();
    albedo_[p] = glm::vec3(0);
    occupied_[p] = 0;
  }
  for (uint32_t i = 0; i < capacity_; ++i)
    if (occupied_[i])
      std::erase_if(rows_[i], [&](const Coupling& e) { return leaving[e.slot] != 0; });
  size_ -= uint32_t(k);
}

std::vector<double> LocalOperator::freshResolvent(int channel) const {
  const size_t C = capacity_;
  Matrix m(C * C, 0.0);
  for (size_t i = 0; i < C; ++i) {
    m[i * C + i] = 1.0;
    for (const Coupling& e : rows_[i]) m[i * C + e.slot] -= double(albedo_[i][channel]) * e.value;
  }
  if (!invert(m, int(C))) throw Error("local operator: I - X of the local set is singular");
  return m;
}

void LocalOperator::refresh() {
  Matrix fresh[3];
  for (int c = 0; c < 3; ++c) fresh[c] = freshResolvent(c);
  for (int c = 0; c < 3; ++c) r_[c] = std::move(fresh[c]);
}

double LocalOperator::drift() const {
  const size_t C = capacity_;
  double worst = 0;
  for (int c = 0; c < 3; ++c) {
    const Matrix fresh = freshResolvent(c);
    for (size_t i = 0; i < C; ++i) {
      if (!occupied_[i]) continue;
      double diff = 0, norm = 0;
      for (size_t j = 0; j < C; ++j) {
        diff += std::abs(r_[c][i * C + j] - fresh[i * C + j]);
        norm += std::abs(fresh[i * C + j]);
      }
      const double e = diff / norm;
      worst = std::isfinite(e) ? std::max(worst, e) : INFINITY;
    }
  }
  return worst;
}

std::vector<glm::dvec3> LocalOperator::radiosity(const std::vector<glm::dvec3>& b) const {
  if (b.size() != capacity_)
    throw Error("local operator: a vector of " + std::to_string(b.size()) + " for " + std::to_string(capacity_) +
                " slots");
  const int C = int(capacity_);
  std::vector<glm::dvec3> out(capacity_);
  std::vector<double> x(capacity_), y(capacity_);
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < C; ++i) x[i] = b[i][c];
    cblas_dgemv(CblasRowMajor, CblasNoTrans, C, C, 1.0, r_[c].data(), C, x.data(), 1, 0.0, y.data(), 1);
    for (int i = 0; i < C; ++i) out[i][c] = y[i];
  }
  return out;
}

std::vector<glm::dvec3> LocalOperator::irradiance(const std::vector<glm::dvec3>& b) const {
  const std::vector<glm::dvec3> B = radiosity(b);
  std::vector<glm::dvec3> h(capacity_, glm::dvec3(0));
  for (uint32_t i = 0; i < capacity_; ++i)
    for (const Coupling& e : rows_[i]) h[i] += double(e.value) * B[e.slot];
  return h;
}

}  // namespace bounce::local
