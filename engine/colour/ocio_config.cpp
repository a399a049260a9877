#include "engine/colour/ocio_config.h"

namespace OCIO = OCIO_NAMESPACE;

namespace bounce::colour {

namespace {

OCIO::TransformRcPtr builtin(const char* style, OCIO::TransformDirection direction) {
  auto t = OCIO::BuiltinTransform::Create();
  t->setStyle(style);
  t->setDirection(direction);
  return t;
}

// Linear values in [0,1] -> sRGB-encoded, clipping everything else.
OCIO::TransformRcPtr clipAndEncodeSrgb() {
  auto clip = OCIO::RangeTransform::Create();
  clip->setMinInValue(0.0);
  clip->setMinOutValue(0.0);
  clip->setMaxInValue(1.0);
  clip->setMaxOutValue(1.0);

  // ExponentWithLinear's forward direction decodes; inverse encodes. Alpha gets gamma 1,
  // offset 0 (unchanged; the display transform keeps the input alpha anyway).
  auto curve = OCIO::ExponentWithLinearTransform::Create();
  const double gamma[4] = {2.4, 2.4, 2.4, 1.0};
  const double offset[4] = {0.055, 0.055, 0.055, 0.0};
  curve->setGamma(gamma);
  curve->setOffset(offset);
  curve->setDirection(OCIO::TRANSFORM_DIR_INVERSE);

  auto group = OCIO::GroupTransform::Create();
  group->appendTransform(clip);
  group->appendTransform(curve);
  return group;
}

// Scene-linear Rec.709 -> ACES 1.0 SDR-video output, display-referred CIE XYZ D65.
// Rec.709 reaches ACES2065-1 (AP0) through OCIO's Bradford-adapted utility matrices, the
// same route the ACES studio configs take.
OCIO::TransformRcPtr acesSdrVideo() {
  auto group = OCIO::GroupTransform::Create();
  group->appendTransform(builtin("UTILITY - ACES-AP1_to_LINEAR-REC709_BFD", OCIO::TRANSFORM_DIR_INVERSE));
  group->appendTransform(builtin("UTILITY - ACES-AP1_to_CIE-XYZ-D65_BFD", OCIO::TRANSFORM_DIR_FORWARD));
  group->appendTransform(builtin("UTILITY - ACES-AP0_to_CIE-XYZ-D65_BFD", OCIO::TRANSFORM_DIR_INVERSE));
  group->appendTransform(builtin("ACES-OUTPUT - ACES2065-1_to_CIE-XYZ-D65 - SDR-VIDEO_1.0",
                                 OCIO::TRANSFORM_DIR_FORWARD));
  return group;
}

OCIO::ConstConfigRcPtr buildConfig() {
  auto config = OCIO::Config::Create();

  auto linear = OCIO::ColorSpace::Create(OCIO::REFERENCE_SPACE_SCENE);
  linear->setName(kWorkingSpace);
  linear->setDescription("Scene-linear Rec.709 / sRGB primaries, D65 white");
  config->addColorSpace(linear);
  config->setRole(OCIO::ROLE_SCENE_LINEAR, kWorkingSpace);
  config->setRole(OCIO::ROLE_DEFAULT, kWorkingSpace);

  auto srgb = OCIO::ColorSpace::Create(OCIO::REFERENCE_SPACE_SCENE);
  srgb->setName("sRGB");
  srgb->setDescription("sRGB-encoded Rec.709, clipped to [0,1]");
  srgb->setTransform(clipAndEncodeSrgb(), OCIO::COLORSPACE_DIR_FROM_REFERENCE);
  config->addColorSpace(srgb);

  auto raw = OCIO::ColorSpace::Create(OCIO::REFERENCE_SPACE_SCENE);
  raw->setName("raw");
  raw->setIsData(true);
  config->addColorSpace(raw);

  // The ACES view goes scene -> display reference (XYZ D65) -> sRGB display encoding.
  auto aces = OCIO::ViewTransform::Create(OCIO::REFERENCE_SPACE_SCENE);
  aces->setName("ACES 1.0 SDR-video");
  aces->setTransform(acesSdrVideo(), OCIO::VIEWTRANSFORM_DIR_FROM_REFERENCE);
  config->addViewTransform(aces);

  auto srgbDisplay = OCIO::ColorSpace::Create(OCIO::REFERENCE_SPACE_DISPLAY);
  srgbDisplay->setName("sRGB - Display");
  srgbDisplay->setTransform(builtin("DISPLAY - CIE-XYZ-D65_to_sRGB", OCIO::TRANSFORM_DIR_FORWARD),
                            OCIO::COLORSPACE_DIR_FROM_REFERENCE);
  config->addColorSpace(srgbDisplay);

  config->addDisplayView(kDisplay, "Standard", "sRGB", "");
  config->addDisplayView(kDisplay, "ACES", "ACES 1.0 SDR-video", "sRGB - Display", "", "", "");
  config->addDisplayView(kDisplay, "Raw", "raw", "");
  config->setActiveDisplays(kDisplay);
  config->validate();  // throws OCIO::Exception: a bug here, not a user error
  return config;
}

}  // namespace

OCIO::ConstConfigRcPtr bounceOcioConfig() {
  static const OCIO::ConstConfigRcPtr config = buildConfig();
  return config;
}

std::vector<std::string> displayViews() {
  auto config = bounceOcioConfig();
  std::vector<std::string> views;
  for (int i = 0; i < config->getNumViews(kDisplay); ++i) views.push_back(config->getView(kDisplay, i));
  return views;
}

}  // namespace bounce::colour
