// CPU path of the OpenColorIO display transform (engine/colour/display_transform.h).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/colour/display_transform.h"
#include "engine/colour/ocio_config.h"
#include "engine/colour/srgb.h"
#include "engine/error.h"

using namespace bounce::colour;

namespace {

// Grey RGBA pixels with alpha 0.5 so alpha handling is visible.
std::vector<float> greyPixels(const std::vector<float>& values) {
  std::vector<float> px;
  for (float v : values) px.insert(px.end(), {v, v, v, 0.5f});
  return px;
}

std::vector<float> ramp(int steps, float max = 1.0f) {
  std::vector<float> v;
  for (int i = 0; i <= steps; ++i) v.push_back(max * float(i) / float(steps));
  return v;
}

std::vector<float> apply(const DisplayTransform& t, std::vector<float> px, float ev) {
  t.applyCpu(px.data(), px.size() / 4, ev);
  return px;
}

// The sRGB curve with the break point OCIO derives from gamma 2.4 and offset 0.055 so both
// segments meet with equal slope (instead of IEC's rounded 0.0031308 / 12.92).
double srgbEncodeC1(double x) {
  const double gamma = 2.4, offset = 0.055;
  const double encodedBreak = offset / (gamma - 1.0);
  const double linearBreak = std::pow((encodedBreak + offset) / (1.0 + offset), gamma);
  return x <= linearBreak ? x * encodedBreak / linearBreak
                          : (1.0 + offset) * std::pow(x, 1.0 / gamma) - offset;
}

}  // namespace

TEST(ColourDisplayCpu, ViewsOfTheConfig) {
  EXPECT_EQ(displayViews(), (std::vector<std::string>{"Standard", "ACES", "Raw"}));
  EXPECT_THROW(DisplayTransform("Filmic"), bounce::Error);
  try {
    DisplayTransform t("Filmic");
  } catch (const bounce::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'Filmic'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Standard"), std::string::npos) << e.what();
  }
}

TEST(ColourDisplayCpu, StandardMatchesIecSrgbOnARamp) {
  DisplayTransform standard("Standard");
  std::vector<float> in = ramp(10000);
  std::vector<float> out = apply(standard, greyPixels(in), 0.0f);
  double maxIec = 0.0, maxC1 = 0.0;
  for (size_t i = 0; i < in.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      maxIec = std::max(maxIec, std::abs(double(out[i * 4 + c]) - srgbEncodeIec(in[i])));
      maxC1 = std::max(maxC1, std::abs(double(out[i * 4 + c]) - srgbEncodeC1(in[i])));
    }
  EXPECT_LT(maxIec, 1e-5);  // the specification's curve, to well below an 8-bit step
  EXPECT_LT(maxC1, 1e-6);   // and exactly the curve ocio_config.h says OCIO computes
}

TEST(ColourDisplayCpu, ExposurePlusOneDoublesLinearInput) {
  for (const char* view : {"Standard", "ACES", "Raw"}) {
    DisplayTransform t(view);
    std::vector<float> in = ramp(64, 4.0f);
    std::vector<float> doubled;
    for (float v : in) doubled.push_back(2.0f * v);
    std::vector<float> exposed = apply(t, greyPixels(in), 1.0f);
    std::vector<float> reference = apply(t, greyPixels(doubled), 0.0f);
    EXPECT_EQ(exposed, reference) << view;
    // -2 EV is a quarter.
    std::vector<float> quarter;
    for (float v : in) quarter.push_back(0.25f * v);
    EXPECT_EQ(apply(t, greyPixels(in), -2.0f), apply(t, greyPixels(quarter), 0.0f)) << view;
  }
  EXPECT_EQ(displayParams(1.0f).exposureScale, 2.0f);
  EXPECT_EQ(displayParams(-3.0f).exposureScale, 0.125f);
}

TEST(ColourDisplayCpu, StandardClipsOutsideZeroToOne) {
  DisplayTransform standard("Standard");
  std::vector<float> out = apply(standard, greyPixels({1.0f, 1.0001f, 1.5f, 10.0f, 1e6f, -0.5f}), 0.0f);
  for (int i = 0; i < 5; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(out[i * 4 + c], 1.0f) << i;
  EXPECT_EQ(out[5 * 4], 0.0f);
  // Exposure applies before the clip: 0.6 at +1 EV is over white.
  EXPECT_FLOAT_EQ(apply(standard, greyPixels({0.6f}), 1.0f)[0], 1.0f);
}

TEST(ColourDisplayCpu, RawPassesThrough) {
  DisplayTransform raw("Raw");
  std::vector<float> px = {0.25f, 3.0f, -1.0f, 0.75f, 1e4f, 0.0f, 1e-7f, 0.1f};
  EXPECT_EQ(apply(raw, px, 0.0f), px);
  std::vector<float> exposed = apply(raw, px, 2.0f);
  for (size_t i = 0; i < px.size(); ++i) EXPECT_EQ(exposed[i], (i % 4 == 3) ? px[i] : 4.0f * px[i]);
}

TEST(ColourDisplayCpu, AlphaIsUntouched) {
  for (const char* view : {"Standard", "ACES", "Raw"}) {
    DisplayTransform t(view);
    std::vector<float> px = {0.5f, 0.2f, 0.1f, 0.3f, 8.0f, 0.0f, 2.0f, 0.999f, 0.0f, 0.0f, 0.0f, 0.0f};
    std::vector<float> out = apply(t, px, 1.5f);
    EXPECT_EQ(out[3], 0.3f) << view;
    EXPECT_EQ(out[7], 0.999f) << view;
    EXPECT_EQ(out[11], 0.0f) << view;
  }
}

TEST(ColourDisplayCpu, AcesRollsOffHighlightsInsteadOfClipping) {
  DisplayTransform aces("ACES");
  std::vector<float> in = {0.0f, 0.01f, 0.18f, 1.0f, 2.0f, 4.0f, 8.0f, 16.0f};
  std::vector<float> out = apply(aces, greyPixels(in), 0.0f);
  for (size_t i = 1; i < in.size(); ++i) {
    EXPECT_GT(out[i * 4], out[(i - 1) * 4]) << "not increasing at " << in[i];
    EXPECT_LT(out[i * 4], 1.0f) << in[i];
    // Neutral stays neutral.
    EXPECT_NEAR(out[i * 4 + 1], out[i * 4], 1e-4) << in[i];
    EXPECT_NEAR(out[i * 4 + 2], out[i * 4], 1e-4) << in[i];
  }
  // A tone curve, not the plain encode: mid grey lands darker than sRGB(0.18) = 0.46.
  EXPECT_LT(out[2 * 4], srgbEncodeIec(0.18f) - 0.02f);
}

TEST(ColourDisplayCpu, LargeBuffersAreProcessedInFull) {
  // More than one internal chunk, with a marker in the last pixel.
  DisplayTransform standard("Standard");
  std::vector<float> px(10001 * 4, 0.0f);
  px[10000 * 4] = 0.5f;
  px[10000 * 4 + 3] = 1.0f;
  standard.applyCpu(px.data(), 10001, 0.0f);
  EXPECT_NEAR(px[10000 * 4], srgbEncodeIec(0.5f), 1e-6);
  EXPECT_EQ(px[10000 * 4 + 3], 1.0f);
}
