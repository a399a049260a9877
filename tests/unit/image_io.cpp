// Image file round trips, orientation, and rejection of bad input (engine/image/image_io.h).
#include <gtest/gtest.h>

#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <OpenEXR/ImfArray.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "engine/error.h"
#include "engine/image/image_io.h"

namespace fs = std::filesystem;
using namespace bounce::image;

namespace {

class ImageIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bounce_image_io_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }
  fs::path dir_;
};

// A non-square image with HDR, negative and tiny values and a distinct value per pixel.
ImageRGBA32F testImage(uint32_t w, uint32_t h) {
  ImageRGBA32F img(w, h);
  std::mt19937 rng(1234);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = std::ldexp(u(rng), int(i % 17) - 8);
  img.at(0, 0)[0] = 1000.0f;  // marks the top-left corner
  img.at(w - 1, h - 1)[0] = 1e-20f;
  return img;
}

void writeBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

std::string readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void truncateFile(const fs::path& path) { fs::resize_file(path, fs::file_size(path) / 2); }

// The message must name the file so a user knows which input is bad.
template <class F>
void expectErrorNaming(const fs::path& path, F&& f, const char* alsoContains = nullptr) {
  try {
    f();
    FAIL() << "no bounce::Error for " << path;
  } catch (const bounce::Error& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    if (alsoContains) {
      EXPECT_NE(msg.find(alsoContains), std::string::npos) << msg;
    }
  }
}

}  // namespace

TEST_F(ImageIo, ExrFloatRoundTripIsBitExact) {
  ImageRGBA32F img = testImage(7, 3);
  writeExr(file("a.exr"), img, ExrPixelType::Float);
  ImageRGBA32F back = readExr(file("a.exr"));
  ASSERT_EQ(back.width, 7u);
  ASSERT_EQ(back.height, 3u);
  ASSERT_EQ(back.pixels.size(), img.pixels.size());
  EXPECT_EQ(std::memcmp(back.pixels.data(), img.pixels.data(), img.pixels.size() * 4), 0);
}

TEST_F(ImageIo, ExrHalfRoundTripWithinHalfPrecision) {
  ImageRGBA32F img = testImage(5, 4);
  writeExr(file("h.exr"), img, ExrPixelType::Half);
  ImageRGBA32F back = readExr(file("h.exr"));
  ASSERT_EQ(back.pixels.size(), img.pixels.size());
  for (size_t i = 0; i < img.pixels.size(); ++i) {
    float a = img.pixels[i], b = back.pixels[i];
    // 11-bit significand: relative error <= 2^-11; below the normal range (6.1e-5) the
    // spacing is 2^-24 so absolute error <= 2^-25.
    float tolerance = std::max(std::abs(a) * 0x1p-11f, 0x1p-25f);
    EXPECT_LE(std::abs(a - b), tolerance) << "value " << i << ": " << a << " -> " << b;
  }
  // Half really is stored (the file is not secretly float).
  EXPECT_NE(back.at(0, 0)[1], img.at(0, 0)[1]);
}

TEST_F(ImageIo, ExrTopLeftIsFirstPixelForOtherReaders) {
  ImageRGBA32F img(4, 2);
  img.at(0, 0)[0] = 0.75f;  // top-left red
  writeExr(file("o.exr"), img);
  // Read with OpenEXR's own RGBA interface: pixel (min.x, min.y) is the top-left one.
  Imf::RgbaInputFile in(file("o.exr").string().c_str());
  Imath::Box2i dw = in.dataWindow();
  Imf::Array2D<Imf::Rgba> px(2, 4);
  in.setFrameBuffer(&px[0][0] - dw.min.x - dw.min.y * 4, 1, 4);
  in.readPixels(dw.min.y, dw.max.y);
  EXPECT_EQ(float(px[0][0].r), 0.75f);
  EXPECT_EQ(float(px[1][0].r), 0.0f);
  EXPECT_EQ(float(px[0][0].a), 0.0f);
}

TEST_F(ImageIo, ExrWithoutAlphaReadsOpaque) {
  Imf::Header header(2, 1);
  header.channels().insert("R", Imf::Channel(Imf::FLOAT));
  header.channels().insert("G", Imf::Channel(Imf::FLOAT));
  header.channels().insert("B", Imf::Channel(Imf::FLOAT));
  float rgb[2][3] = {{1, 2, 3}, {4, 5, 6}};
  Imf::FrameBuffer fb;
  for (int c = 0; c < 3; ++c)
    fb.insert(std::string(1, "RGB"[c]),
              Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(&rgb[0][c]), 12, 24));
  {
    Imf::OutputFile out(file("rgb.exr").string().c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(1);
  }
  ImageRGBA32F img = readExr(file("rgb.exr"));
  EXPECT_EQ(img.at(1, 0)[0], 4.0f);
  EXPECT_EQ(img.at(1, 0)[2], 6.0f);
  EXPECT_EQ(img.at(0, 0)[3], 1.0f);
}

TEST_F(ImageIo, PfmRoundTripKeepsRgbAndOrientation) {
  ImageRGBA32F img = testImage(6, 5);
  writePfm(file("a.pfm"), img);
  ImageRGBA32F back = readPfm(file("a.pfm"));
  ASSERT_EQ(back.width, 6u);
  ASSERT_EQ(back.height, 5u);
  for (uint32_t y = 0; y < 5; ++y)
    for (uint32_t x = 0; x < 6; ++x) {
      for (int c = 0; c < 3; ++c) EXPECT_EQ(back.at(x, y)[c], img.at(x, y)[c]) << x << "," << y;
      EXPECT_EQ(back.at(x, y)[3], 1.0f);  // PF has no alpha
    }
  EXPECT_EQ(back.at(0, 0)[0], 1000.0f);  // top-left stays top-left
}

TEST_F(ImageIo, PfmStoresBottomRowFirstLittleEndian) {
  ImageRGBA32F img(2, 2);
  img.at(0, 1)[0] = 3.5f;  // bottom-left red: the first value in the file
  img.at(0, 0)[0] = 7.0f;  // top-left red: first value of the second stored row
  writePfm(file("b.pfm"), img);
  std::string bytes = readBytes(file("b.pfm"));
  const std::string header = "PF\n2 2\n-1.0\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  ASSERT_EQ(bytes.size(), header.size() + 2 * 2 * 3 * 4);
  auto floatAt = [&](size_t index) {
    uint32_t bits = 0;
    for (int b = 0; b < 4; ++b) bits |= uint32_t(uint8_t(bytes[header.size() + index * 4 + b])) << (8 * b);
    return std::bit_cast<float>(bits);
  };
  EXPECT_EQ(floatAt(0), 3.5f);
  EXPECT_EQ(floatAt(6), 7.0f);
}

TEST_F(ImageIo, PfmReadsBigEndianAndGreyscale) {
  auto be = [](float v) {
    uint32_t bits = std::bit_cast<uint32_t>(v);
    std::string s(4, '\0');
    for (int b = 0; b < 4; ++b) s[b] = char(bits >> (24 - 8 * b));
    return s;
  };
  // 1x2 greyscale, big-endian: bottom row 0.25, top row 2.0.
  writeBytes(file("g.pfm"), "Pf\n1 2\n1.0\n" + be(0.25f) + be(2.0f));
  ImageRGBA32F img = readPfm(file("g.pfm"));
  ASSERT_EQ(img.height, 2u);
  EXPECT_EQ(img.at(0, 0)[0], 2.0f);
  EXPECT_EQ(img.at(0, 0)[2], 2.0f);
  EXPECT_EQ(img.at(0, 1)[1], 0.25f);
}

TEST_F(ImageIo, PngRoundTripIsExact) {
  ImageRGBA8 img(5, 3);
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = uint8_t(i * 37 + 11);
  writePng(file("a.png"), img);
  ImageRGBA8 back = readPng(file("a.png"));
  ASSERT_EQ(back.width, 5u);
  ASSERT_EQ(back.height, 3u);
  EXPECT_EQ(back.pixels, img.pixels);
}

TEST_F(ImageIo, WriteHdrPicksFormatByExtension) {
  ImageRGBA32F img = testImage(3, 2);
  writeHdr(file("x.EXR"), img);
  EXPECT_EQ(readExr(file("x.EXR")).pixels, img.pixels);  // EXR keeps alpha, PFM would not
  writeHdr(file("x.pfm"), img);
  EXPECT_EQ(readBytes(file("x.pfm")).substr(0, 3), "PF\n");
  EXPECT_EQ(readHdr(file("x.pfm")).at(0, 0)[0], 1000.0f);
  expectErrorNaming(file("x.png"), [&] { writeHdr(file("x.png"), img); }, "extension");
}

TEST_F(ImageIo, TruncatedAndCorruptFilesThrow) {
  ImageRGBA32F img = testImage(64, 64);
  writeExr(file("t.exr"), img);
  truncateFile(file("t.exr"));
  expectErrorNaming(file("t.exr"), [&] { readExr(file("t.exr")); });

  writePfm(file("t.pfm"), img);
  truncateFile(file("t.pfm"));
  expectErrorNaming(file("t.pfm"), [&] { readPfm(file("t.pfm")); }, "truncated");

  ImageRGBA8 ldr(64, 64);
  for (size_t i = 0; i < ldr.pixels.size(); ++i) ldr.pixels[i] = uint8_t((i * 7919) >> 3);
  writePng(file("t.png"), ldr);
  truncateFile(file("t.png"));
  expectErrorNaming(file("t.png"), [&] { readPng(file("t.png")); });

  writeBytes(file("junk.exr"), "this is not an image");
  expectErrorNaming(file("junk.exr"), [&] { readExr(file("junk.exr")); });
  writeBytes(file("junk.pfm"), "P6\n1 1\n255\nabc");
  expectErrorNaming(file("junk.pfm"), [&] { readPfm(file("junk.pfm")); });
  writeBytes(file("junk.png"), "this is not an image");
  expectErrorNaming(file("junk.png"), [&] { readPng(file("junk.png")); });

  expectErrorNaming(file("missing.exr"), [&] { readExr(file("missing.exr")); });
  expectErrorNaming(file("missing.pfm"), [&] { readPfm(file("missing.pfm")); });
  expectErrorNaming(file("missing.png"), [&] { readPng(file("missing.png")); });
}

TEST_F(ImageIo, AbsurdSizesAreRejected) {
  writeBytes(file("huge.pfm"), "PF\n100000 100000\n-1.0\n");
  expectErrorNaming(file("huge.pfm"), [&] { readPfm(file("huge.pfm")); }, "larger than");
  writeBytes(file("neg.pfm"), "PF\n-4 4\n-1.0\n");
  expectErrorNaming(file("neg.pfm"), [&] { readPfm(file("neg.pfm")); });

  // A PNG signature and IHDR claiming 20000 x 2: small enough for stb's own limits.
  std::string png = "\x89PNG\r\n\x1a\n";
  png += std::string("\0\0\0\x0d", 4) + "IHDR";
  png += std::string("\0\0\x4e\x20\0\0\0\x02\x08\x06\0\0\0", 13);
  png += std::string("\0\0\0\0", 4);  // CRC (stb does not check it)
  writeBytes(file("huge.png"), png);
  expectErrorNaming(file("huge.png"), [&] { readPng(file("huge.png")); }, "larger than");

  // A valid EXR header with a 20000-pixel-wide data window and no pixel data.
  {
    Imf::Header header(20000, 2);
    header.channels().insert("R", Imf::Channel(Imf::HALF));
    Imf::OutputFile out(file("huge.exr").string().c_str(), header);
  }
  expectErrorNaming(file("huge.exr"), [&] { readExr(file("huge.exr")); }, "larger than");
}

TEST_F(ImageIo, WritersRejectBadImagesAndPaths) {
  ImageRGBA32F wrongSize(4, 4);
  wrongSize.pixels.resize(10);
  expectErrorNaming(file("w.exr"), [&] { writeExr(file("w.exr"), wrongSize); }, "values");
  expectErrorNaming(file("w.pfm"), [&] { writePfm(file("w.pfm"), wrongSize); }, "values");
  ImageRGBA8 empty;
  expectErrorNaming(file("w.png"), [&] { writePng(file("w.png"), empty); });

  ImageRGBA32F ok(2, 2);
  fs::path noDir = file("no/such/dir/x");
  expectErrorNaming(noDir.string() + ".exr", [&] { writeExr(noDir.string() + ".exr", ok); });
  expectErrorNaming(noDir.string() + ".pfm", [&] { writePfm(noDir.string() + ".pfm", ok); });
  expectErrorNaming(noDir.string() + ".png",
                    [&] { writePng(noDir.string() + ".png", ImageRGBA8(2, 2)); });
}

TEST(ImageQuantize, RoundsAndClamps) {
  ImageRGBA32F img(2, 1);
  float values[8] = {0.0f, 1.0f, 0.5f, 0.2f, -0.3f, 7.0f, NAN, 1.0f / 255.0f * 0.49f};
  std::copy(values, values + 8, img.pixels.begin());
  ImageRGBA8 q = quantizeToRgba8(img);
  const uint8_t expected[8] = {0, 255, 128, 51, 0, 255, 0, 0};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(q.pixels[i], expected[i]) << i;
}
