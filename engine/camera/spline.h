#pragma once
// Interpolation along keyframe tracks.
//  Positions: centripetal Catmull-Rom (alpha = 1/2), which never forms cusps or loops within
//    a segment. C. Yuksel, S. Schaefer, J. Keyser, "Parameterization and Applications of
//    Catmull-Rom Curves", Computer-Aided Design 43(7), 2011. Written in Hermite form with the
//    non-uniform Catmull-Rom tangents.
//  Orientations: squad, a C1 quaternion spline through the keys. K. Shoemake, "Animating
//    Rotation with Quaternion Curves", SIGGRAPH 1985; E. B. Dam, M. Koch, M. Lillholm,
//    "Quaternions, Interpolation and Animation", DIKU-TR-98/5, 1998 (section 6.2).
//  Timing: both curves are C1 in their own parameter (centripetal knots for positions, key
//    index for squad). A monotone cubic time warp through (key time, key knot) maps time to
//    that parameter, so motion is C1 in time however the keys are spaced, yet each key is
//    reached exactly at its time. Slopes at keys are harmonic means of the neighbouring
//    secants, which keeps the warp monotone: F. N. Fritsch, J. Butland, "A Method for
//    Constructing Local Monotone Piecewise Cubic Interpolants", SIAM J. Sci. Stat. Comput.
//    5(2), 1984. Evenly paced keys give a linear warp (constant speed).
// Segment i joins key i and key i+1; u in [0,1] is the fraction of the segment's parameter.
#include <cstddef>
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <span>
#include <vector>

namespace bounce::camera {

struct SegmentParam {
  size_t segment = 0;  // key index at the segment's start
  double u = 0.0;      // 0 at key `segment`, 1 at key `segment + 1`
};

// Where time t falls in strictly increasing `times` (at least one); clamps outside.
SegmentParam locate(std::span<const double> times, double t);

// Time warp of each segment, as the slopes (d knot / d time at its two ends) divided by
// the segment's secant slope; one entry per segment. `knots` must be non-decreasing.
std::vector<glm::dvec2> timeWarpSlopes(std::span<const double> times,
                                       std::span<const double> knots);
// The segment parameter u at time fraction tau of the segment (both in [0,1]).
double warp(glm::dvec2 slopes, double tau);

// Centripetal knots of a point sequence: cumulative square roots of the chord lengths.
std::vector<double> centripetalKnots(std::span<const glm::dvec3> points);

// Point on the segment from points[segment] to points[segment + 1]; the ends of the track
// use reflected phantom points. A single point is returned as is.
glm::dvec3 catmullRom(std::span<const glm::dvec3> points, SegmentParam at);

// The inner control quaternions of squad, one per key. `keys` must be unit length and
// each in the same hemisphere as its predecessor (see alignHemispheres).
std::vector<glm::dquat> squadControls(std::span<const glm::dquat> keys);
glm::dquat squad(std::span<const glm::dquat> keys, std::span<const glm::dquat> controls,
                 SegmentParam at);

// Flips keys so that each has a non-negative dot product with its predecessor: q and -q are
// the same rotation, and interpolation then takes the shorter way between keys.
void alignHemispheres(std::span<glm::dquat> keys);

// Spherical interpolation of unit quaternions, without choosing the shorter arc.
glm::dquat slerpNoFlip(const glm::dquat& a, const glm::dquat& b, double u);

// Unit vector a turned towards unit vector b by fraction u of the angle between them.
glm::dvec3 slerpDirection(const glm::dvec3& a, const glm::dvec3& b, double u);

}  // namespace bounce::camera
