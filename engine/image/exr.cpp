// OpenEXR reading and writing through the OpenEXR 3.1 scanline API.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <Imath/half.h>

#include <exception>
#include <vector>

#include "engine/error.h"
#include "engine/image/image_checks.h"
#include "engine/image/image_io.h"

namespace bounce::image {

namespace {

constexpr const char* kChannels[4] = {"R", "G", "B", "A"};

}  // namespace

void writeExr(const std::filesystem::path& path, const ImageRGBA32F& image, ExrPixelType type) {
  detail::checkWritable("EXR", path, image.width, image.height, image.pixels.size());
  const int w = int(image.width), h = int(image.height);

  // Half output needs its own buffer; float slices point straight at the image.
  std::vector<Imath::half> halves;
  if (type == ExrPixelType::Half) halves.assign(image.pixels.begin(), image.pixels.end());

  const Imf::PixelType pixelType = type == ExrPixelType::Half ? Imf::HALF : Imf::FLOAT;
  const size_t valueSize = type == ExrPixelType::Half ? sizeof(Imath::half) : sizeof(float);
  const char* base = type == ExrPixelType::Half ? reinterpret_cast<const char*>(halves.data())
                                                : reinterpret_cast<const char*>(image.pixels.data());
  try {
    Imf::Header header(w, h);
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer frame;
    for (int c = 0; c < 4; ++c) {
      header.channels().insert(kChannels[c], Imf::Channel(pixelType));
      frame.insert(kChannels[c], Imf::Slice(pixelType, const_cast<char*>(base + c * valueSize),
                                            4 * valueSize, 4 * valueSize * w));
    }
    Imf::OutputFile file(path.string().c_str(), header);
    file.setFrameBuffer(frame);
    file.writePixels(h);
  } catch (const std::exception& e) {
    detail::fail("cannot write EXR", path, e.what());
  }
}

ImageRGBA32F readExr(const std::filesystem::path& path) {
  try {
    Imf::InputFile file(path.string().c_str());
    const Imath::Box2i window = file.header().dataWindow();
    const int64_t w = int64_t(window.max.x) - window.min.x + 1;
    const int64_t h = int64_t(window.max.y) - window.min.y + 1;
    detail::checkHeaderSize("EXR", path, w, h);

    const Imf::ChannelList& channels = file.header().channels();
    if (!channels.findChannel("R") && !channels.findChannel("G") && !channels.findChannel("B"))
      detail::fail("EXR", path, "has no R, G or B channel");

    ImageRGBA32F image{uint32_t(w), uint32_t(h)};
    Imf::FrameBuffer frame;
    for (int c = 0; c < 4; ++c) {
      // Slice::Make offsets the base pointer by the data window origin for us; missing
      // channels are filled (0 for colour, 1 for alpha). Half channels convert to float.
      frame.insert(kChannels[c],
                   Imf::Slice::Make(Imf::FLOAT, image.pixels.data() + c, window,
                                    4 * sizeof(float), 4 * sizeof(float) * size_t(w), 1, 1,
                                    c == 3 ? 1.0 : 0.0));
    }
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
    return image;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    detail::fail("cannot read EXR", path, e.what());
  }
}

}  // namespace bounce::image
