#pragma once
// Interpolation along keyframe tracks.
//  Positions: centripetal Catmull-Rom (alpha = 1/2), which never forms cusps or loops within
//    a segment. C. Yuksel, S. Schaefer, J. Keyser, "Parameterization and Applications of
//    Catmull-Rom Curves", Computer-Aided Design 43(7), 2011. Written in Hermite form with the
//    non-uniform Catmull-Rom tangents.
//  Orientations: squad, a C1 quaternion spline through the keys. K. Shoemake, "Animating
//    Rotation with Quaternion Curves", SIGGRAPH 1985; E. B. Dam, M. Koch, M. Lillholm,
//    "Quaternions, Interpolation and Animation", DIKU-TR-98/5, 1998 (section 6.2).
// Segment i joins key i and key i+1; u in [0,1] is the fraction of the segment's time.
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
