#pragma once
// bounce's OpenColorIO configuration, built in code: Debian ships no .ocio files and
// OCIO 2.1 has no built-in configs. Everything is made of OCIO's analytic transforms, so no
// view needs LUT textures or uniforms on the GPU.
//
//   colour space "lin_rec709"  scene-linear, Rec.709/sRGB primaries, D65: the engine's
//                              working space; roles scene_linear and default point at it.
//   colour space "sRGB"        clip to [0,1], then the sRGB curve (display-encoded).
//   colour space "raw"         data, no conversion.
//   display "sRGB", views:
//     "Standard"  lin_rec709 -> sRGB: plain encode, values outside [0,1] clip.
//     "ACES"      ACES 1.0 Output Transform, SDR video (RRT + ODT tone scale, via the
//                 "ACES 1.0 SDR-video" view transform), on the sRGB display colour space:
//                 a filmic curve that rolls HDR highlights off instead of clipping.
//     "Raw"       no conversion (debugging, or writing linear values to float targets).
//
// The sRGB curve is OCIO's ExponentWithLinearTransform (gamma 2.4, offset 0.055), the same
// curve OCIO's own "DISPLAY - CIE-XYZ-D65_to_sRGB" uses. OCIO derives the break point from
// gamma and offset so the two segments meet with equal slope: linear break 0.00303993 and
// slope 12.9232, where IEC 61966-2-1 rounds to 0.0031308 and 12.92. The two curves differ
// by at most 9.8e-6 (near the break; 1/400 of an 8-bit step) and are identical above
// 0.0031308. No OCIO 2.1 analytic transform reproduces the IEC rounding exactly.
#include <OpenColorIO/OpenColorIO.h>

#include <string>
#include <vector>

namespace bounce::colour {

inline constexpr const char* kWorkingSpace = "lin_rec709";
inline constexpr const char* kDisplay = "sRGB";

// The configuration (built once, thread-safe, immutable).
OCIO_NAMESPACE::ConstConfigRcPtr bounceOcioConfig();

// The views of display "sRGB", in order: Standard, ACES, Raw.
std::vector<std::string> displayViews();

}  // namespace bounce::colour
