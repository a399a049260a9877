#include "engine/camera/spline.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace bounce::camera {

SegmentParam locate(std::span<const double> times, double t) {
  assert(!times.empty());
  const size_t n = times.size();
  if (n == 1 || !(t > times[0])) return {0, 0.0};  // also catches NaN
  if (t >= times[n - 1]) return {n - 2, 1.0};
  const size_t i = size_t(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  return {i, (t - times[i]) / (times[i + 1] - times[i])};
}

std::vector<glm::dvec2> timeWarpSlopes(std::span<const double> times,
                                       std::span<const double> knots) {
  assert(times.size() == knots.size());
  const size_t segments = times.empty() ? 0 : times.size() - 1;
  std::vector<double> secant(segments);
  for (size_t i = 0; i < segments; ++i)
    secant[i] = (knots[i + 1] - knots[i]) / (times[i + 1] - times[i]);
  // Slope at each key: the harmonic mean of the secants either side (0 if either is 0, so
  // the motion comes to rest where the camera holds still); the ends use their one secant.
  auto slopeAtKey = [&](size_t k) {
    if (k == 0) return secant.front();
    if (k == segments) return secant.back();
    const double a = secant[k - 1], b = secant[k];
    return a > 0.0 && b > 0.0 ? 2.0 * a * b / (a + b) : 0.0;
  };
  std::vector<glm::dvec2> slopes(segments, glm::dvec2(1.0));
  for (size_t i = 0; i < segments; ++i)
    if (secant[i] > 0.0) slopes[i] = glm::dvec2(slopeAtKey(i), slopeAtKey(i + 1)) / secant[i];
  return slopes;
}

double warp(glm::dvec2 slopes, double tau) {
  const double t2 = tau * tau, t3 = t2 * tau;
  // Cubic Hermite from 0 to 1 with end slopes slopes.x, slopes.y.
  return (t3 - 2 * t2 + tau) * slopes.x + (-2 * t3 + 3 * t2) + (t3 - t2) * slopes.y;
}

std::vector<double> centripetalKnots(std::span<const glm::dvec3> points) {
  std::vector<double> knots(points.size(), 0.0);
  for (size_t i = 1; i < points.size(); ++i)
    knots[i] = knots[i - 1] + std::sqrt(glm::length(points[i] - points[i - 1]));
  return knots;
}

glm::dvec3 catmullRom(std::span<const glm::dvec3> points, SegmentParam at) {
  const size_t n = points.size();
  assert(n > 0 && (n == 1 || at.segment + 1 < n));
  if (n == 1) return points[0];
  const size_t i = at.segment;
  const glm::dvec3 p1 = points[i], p2 = points[i + 1];
  const glm::dvec3 p0 = i > 0 ? points[i - 1] : 2.0 * p1 - p2;
  const glm::dvec3 p3 = i + 2 < n ? points[i + 2] : 2.0 * p2 - p1;

  // Centripetal knot spacing: the square root of each chord length.
  double d01 = std::sqrt(glm::length(p1 - p0));
  const double d12 = std::sqrt(glm::length(p2 - p1));
  double d23 = std::sqrt(glm::length(p3 - p2));
  if (d12 <= 1e-12) return p1;  // the camera holds still over this segment
  // A repeated neighbour would divide 0 by 0; any positive spacing gives the same point,
  // so use the segment's own.
  if (d01 <= 1e-12) d01 = d12;
  if (d23 <= 1e-12) d23 = d12;

  // Non-uniform Catmull-Rom tangents, scaled to the segment's parameter range.
  const glm::dvec3 m1 = d12 * ((p1 - p0) / d01 - (p2 - p0) / (d01 + d12) + (p2 - p1) / d12);
  const glm::dvec3 m2 = d12 * ((p2 - p1) / d12 - (p3 - p1) / (d12 + d23) + (p3 - p2) / d23);

  const double u = at.u, u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * p1 + (u3 - 2 * u2 + u) * m1 + (-2 * u3 + 3 * u2) * p2 +
         (u3 - u2) * m2;
}

namespace {

// log and exp of unit quaternions, as rotation vectors (axis * half angle).
glm::dvec3 logUnit(const glm::dquat& q) {
  const glm::dvec3 v(q.x, q.y, q.z);
  const double s = glm::length(v);
  if (s < 1e-15) return glm::dvec3(0.0);
  return v * (std::atan2(s, q.w) / s);
}

glm::dquat expPure(const glm::dvec3& r) {
  const double angle = glm::length(r);
  if (angle < 1e-15) return glm::dquat(1.0, r.x, r.y, r.z);
  const glm::dvec3 v = r * (std::sin(angle) / angle);
  return glm::dquat(std::cos(angle), v.x, v.y, v.z);
}

}  // namespace

void alignHemispheres(std::span<glm::dquat> keys) {
  for (size_t i = 1; i < keys.size(); ++i)
    if (glm::dot(keys[i - 1], keys[i]) < 0.0) keys[i] = -keys[i];
}

std::vector<glm::dquat> squadControls(std::span<const glm::dquat> keys) {
  std::vector<glm::dquat> controls(keys.begin(), keys.end());  // the end keys are their own
  for (size_t i = 1; i + 1 < keys.size(); ++i) {
    const glm::dquat inv = glm::conjugate(keys[i]);
    const glm::dvec3 sum = logUnit(inv * keys[i + 1]) + logUnit(inv * keys[i - 1]);
    controls[i] = glm::normalize(keys[i] * expPure(-0.25 * sum));
  }
  return controls;
}

glm::dquat slerpNoFlip(const glm::dquat& a, const glm::dquat& b, double u) {
  const double c = std::clamp(glm::dot(a, b), -1.0, 1.0);
  const double angle = std::acos(c);
  const double s = std::sin(angle);
  if (s < 1e-6) {  // (nearly) the same rotation: a linear blend is exact enough
    glm::dquat q = a * (1.0 - u) + b * u;
    const double len = glm::length(q);
    return len > 1e-12 ? q / len : a;
  }
  return glm::normalize(a * (std::sin((1.0 - u) * angle) / s) + b * (std::sin(u * angle) / s));
}

glm::dquat squad(std::span<const glm::dquat> keys, std::span<const glm::dquat> controls,
                 SegmentParam at) {
  assert(keys.size() == controls.size() && !keys.empty());
  if (keys.size() == 1) return keys[0];
  const size_t i = at.segment;
  const double u = at.u;
  return slerpNoFlip(slerpNoFlip(keys[i], keys[i + 1], u),
                     slerpNoFlip(controls[i], controls[i + 1], u), 2.0 * u * (1.0 - u));
}

glm::dvec3 slerpDirection(const glm::dvec3& a, const glm::dvec3& b, double u) {
  const double c = std::clamp(glm::dot(a, b), -1.0, 1.0);
  const double angle = std::acos(c);
  const double s = std::sin(angle);
  if (s < 1e-6 && c > 0.0) return glm::normalize(a * (1.0 - u) + b * u);
  if (s < 1e-6) {
    // Opposite directions: every great circle joins them; turn about any perpendicular.
    const glm::dvec3 helper = std::abs(a.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 axis = glm::normalize(glm::cross(a, helper));
    const double turn = u * angle;
    return a * std::cos(turn) + glm::cross(axis, a) * std::sin(turn);
  }
  return glm::normalize(a * (std::sin((1.0 - u) * angle) / s) + b * (std::sin(u * angle) / s));
}

}  // namespace bounce::camera
