#pragma once
// Images: tinygltf hands every image's encoded bytes to a loader callback while parsing. Ours
// only keeps them (decoding later, once the file is validated and only for images a material
// uses) and never fails, so a missing or broken texture is a warning instead of a failed load.
#include "engine/scene/scene.h"

#include <tiny_gltf.h>

#include <string>
#include <vector>

namespace bounce::scene::detail {

// Encoded bytes of images given by uri (file or data URI), by image index. Images stored in a
// bufferView are not copied: their bytes are read from the validated buffer afterwards.
struct EncodedImages {
  std::vector<std::vector<uint8_t>> byImage;
};

// tinygltf::LoadImageDataFunction; user_pointer is an EncodedImages.
bool keepEncodedImage(tinygltf::Image* image, const int imageIndex, std::string* err,
                      std::string* warn, int reqWidth, int reqHeight, const unsigned char* bytes,
                      int size, void* userPointer);

// Decodes PNG/JPEG/... to RGBA8. Returns false and a reason if the bytes do not decode.
bool decodeImage(const uint8_t* bytes, size_t size, Texture* out, std::string* why);

// Mean linear RGB of an sRGB-encoded texture; with alphaWeighted, each texel counts by its
// alpha (cut-out texels do not reflect light).
glm::vec3 meanLinearColour(const Texture& texture, bool alphaWeighted);

}  // namespace bounce::scene::detail
