#include "engine/bake/reference.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/error.h"

namespace bounce::bake {

namespace {

using Vector = std::vector<double>;

// y = F x in double.
void multiplyF(const SparseMatrix& F, const Vector& x, Vector& y) {
  y.resize(F.rows);
  for (uint32_t i = 0; i < F.rows; ++i) {
    double s = 0;
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) s += double(F.value[k]) * x[F.column[k]];
    y[i] = s;
  }
}

double maxAbs(const Vector& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double dot(const Vector& a, const Vector& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

struct Channel {
  const SparseMatrix& F;
  Vector rho;
  Vector scratch;

  // y = (I - X) x = x - rho F x
  void applySystem(const Vector& x, Vector& y) {
    multiplyF(F, x, scratch);
    y.resize(x.size());
    for (size_t i = 0; i < x.size(); ++i) y[i] = x[i] - rho[i] * scratch[i];
  }
};

// Solves B = b + X B, i.e. (I - X) B = b, by restarted GMRES (the plain fixed-point iteration
// needs ~ln(tolerance) / ln(rho) sweeps: 30 000 for rho = 0.999; GMRES needs tens). Stops when
// one more fixed-point step would change B by less than tolerance (relative, max norm): that
// change is the residual b + X B - B. Throws when the residual stops falling (I - X singular:
// the bounces never die out) or after maxIterations products.
Vector solveInfinite(Channel& ch, const Vector& b, double tolerance, int maxIterations,
                     const char* channelName, int& iterations, double& lastChange) {
  const size_t n = b.size();
  Vector x = b, r(n), w(n);
  iterations = 0;
  lastChange = 0;
  if (maxAbs(b) == 0) return x;
  const size_t m = std::min<size_t>(n, 100);
  std::vector<Vector> V(m + 1, Vector(n));
  std::vector<Vector> H(m + 1, Vector(m, 0.0));  // H[i][j], Hessenberg, rotated in place
  Vector cs(m), sn(m), g(m + 1), y(m);
  double previous = INFINITY;
  int stagnant = 0;
  auto fail = [&](const std::string& why) {
    return Error("reference: the infinite-bounce iteration " + why + " in the " + channelName +
                 " channel (relative change " + std::to_string(lastChange) + " after " +
                 std::to_string(iterations) +
                 " products): the spectral radius of rho F is >= 1, e.g. a closed set of patches "
                 "with albedo 1");
  };
  for (;;) {
    ch.applySystem(x, r);
    for (size_t i = 0; i < n; ++i) r[i] = b[i] - r[i];
    const double scale = std::max(maxAbs(x), 1e-300);
    lastChange = maxAbs(r) / scale;
    if (lastChange < tolerance) break;
    if (!std::isfinite(lastChange)) throw fail("diverged");
    if (lastChange > 0.5 * previous) {
      if (++stagnant >= 3) throw fail("stopped converging");
    } else {
      stagnant = 0;
    }
    previous = std::min(previous, lastChange);
    if (iterations >= maxIterations)
      throw fail("did not converge in " + std::to_string(maxIterations) + " iterations");

    const double beta = std::sqrt(dot(r, r));
    for (size_t i = 0; i < n; ++i) V[0][i] = r[i] / beta;
    std::fill(g.begin(), g.end(), 0.0);
    g[0] = beta;
    size_t j = 0;
    for (; j < m && iterations < maxIterations; ++j) {
      ch.applySystem(V[j], w);
      ++iterations;
      for (size_t i = 0; i <= j; ++i) {  // modified Gram-Schmidt
        H[i][j] = dot(w, V[i]);
        for (size_t k = 0; k < n; ++k) w[k] -= H[i][j] * V[i][k];
      }
      H[j + 1][j] = std::sqrt(dot(w, w));
      const bool breakdown = H[j + 1][j] <= 1e-300;
      if (!breakdown)
        for (size_t k = 0; k < n; ++k) V[j + 1][k] = w[k] / H[j + 1][j];
      for (size_t i = 0; i < j; ++i) {  // earlier rotations
        const double a = H[i][j], c = H[i + 1][j];
        H[i][j] = cs[i] * a + sn[i] * c;
        H[i + 1][j] = -sn[i] * a + cs[i] * c;
      }
      const double d = std::hypot(H[j][j], H[j + 1][j]);
      cs[j] = d > 0 ? H[j][j] / d : 1.0;
      sn[j] = d > 0 ? H[j + 1][j] / d : 0.0;
      H[j][j] = d;
      H[j + 1][j] = 0;
      g[j + 1] = -sn[j] * g[j];
      g[j] = cs[j] * g[j];
      // |g[j+1]| is the 2-norm of the residual, an upper bound of its max norm.
      if (breakdown || std::abs(g[j + 1]) < 0.25 * tolerance * scale) {
        ++j;
        break;
      }
    }
    // x += V y with H y = g (upper triangular j x j)
    for (size_t i = j; i-- > 0;) {
      double s = g[i];
      for (size_t k = i + 1; k < j; ++k) s -= H[i][k] * y[k];
      y[i] = H[i][i] != 0 ? s / H[i][i] : 0.0;
    }
    for (size_t i = 0; i < j; ++i)
      for (size_t k = 0; k < n; ++k) x[k] += y[i] * V[i][k];
  }
  // B = b + X B with b >= 0 and X >= 0 gives B >= b: an exact solution below b is the
  // resolvent of a series that diverges.
  bool nonNegative = true;
  for (double v : b) nonNegative = nonNegative && v >= 0;
  if (nonNegative) {
    const double slack = 1e-9 * maxAbs(x);
    for (size_t i = 0; i < n; ++i)
      if (x[i] < b[i] - slack) throw fail("converged to a negative solution");
  }
  return x;
}

}  // namespace

std::vector<glm::dvec3> referenceIndirect(const SparseMatrix& F, const std::vector<glm::vec3>& albedo,
                                          const std::vector<glm::vec3>& B0, int bounces,
                                          double tolerance, int maxIterations, ReferenceStats* stats) {
  validateTransportInputs(F, albedo, "reference");
  const uint32_t n = F.rows;
  if (B0.size() != n)
    throw Error("reference: " + std::to_string(B0.size()) + " primary radiosities for " +
                std::to_string(n) + " patches");
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(B0[i][c]))
        throw Error("reference: primary radiosity of patch " + std::to_string(i) + " is not finite");
  if (bounces != kInfiniteBounces && (bounces < 1 || bounces > kMaxBounces))
    throw Error("reference: bounces = " + std::to_string(bounces) + ", expected 1.." +
                std::to_string(kMaxBounces) + " or infinite");
  if (!(tolerance > 0 && tolerance < 1))
    throw Error("reference: tolerance " + std::to_string(tolerance) + ", expected in (0, 1)");
  if (maxIterations < 1)
    throw Error("reference: maxIterations " + std::to_string(maxIterations) + ", expected >= 1");

  const char* channelName[3] = {"red", "green", "blue"};
  std::vector<glm::dvec3> H(n);
  ReferenceStats total;
  for (int c = 0; c < 3; ++c) {
    Channel ch{F, Vector(n), {}};
    Vector b(n);
    for (uint32_t i = 0; i < n; ++i) {
      ch.rho[i] = albedo[i][c];
      b[i] = B0[i][c];
    }
    // H = F S with S = sum_{k<K} X^k B0 (finite) or S = (I - X)^-1 B0 = B (infinite).
    Vector S;
    if (bounces == kInfiniteBounces) {
      int iterations = 0;
      double change = 0;
      S = solveInfinite(ch, b, tolerance, maxIterations, channelName[c], iterations, change);
      total.iterations = std::max(total.iterations, iterations);
      total.lastChange = std::max(total.lastChange, change);
    } else {
      S = b;
      Vector v = b, Fv;
      for (int k = 1; k < bounces; ++k) {
        multiplyF(F, v, Fv);
        for (uint32_t i = 0; i < n; ++i) {
          v[i] = ch.rho[i] * Fv[i];
          S[i] += v[i];
        }
      }
      total.iterations = bounces;
    }
    Vector h;
    multiplyF(F, S, h);
    for (uint32_t i = 0; i < n; ++i) H[i][c] = h[i];
  }
  if (stats) *stats = total;
  return H;
}

std::vector<glm::dvec3> referenceVertexGather(const SparseMatrix& G, const std::vector<glm::vec3>& albedo,
                                              const std::vector<glm::vec3>& B0, const std::vector<glm::vec3>& H) {
  if (albedo.size() != G.cols || B0.size() != G.cols || H.size() != G.cols || G.rowStart.size() != size_t(G.rows) + 1)
    throw Error("referenceVertexGather: sizes disagree");
  std::vector<glm::dvec3> B(G.cols);
  for (size_t j = 0; j < B.size(); ++j) B[j] = glm::dvec3(B0[j]) + glm::dvec3(albedo[j]) * glm::dvec3(H[j]);
  std::vector<glm::dvec3> E(G.rows, glm::dvec3(0));
  for (uint32_t v = 0; v < G.rows; ++v)
    for (uint64_t k = G.rowStart[v]; k < G.rowStart[v + 1]; ++k) E[v] += double(G.value[k]) * B[G.column[k]];
  return E;
}

}  // namespace bounce::bake
