#pragma once
// Values on the apps' command lines: numbers in a range, comma-separated lists, WxH sizes.
// Each throws bounce::Error naming the flag and the text.
#include <charconv>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "engine/error.h"

namespace bounce::cli {

// `text` as a number in lo..hi, or bounce::Error "<flag> <text>: expected a number in lo..hi".
template <class T>
T number(const std::string& flag, const std::string& text, T lo, T hi) {
  T value{};
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !(value >= lo && value <= hi))
    throw Error(flag + " " + text + ": expected a number in " + std::to_string(lo) + ".." + std::to_string(hi));
  return value;
}

// The comma-separated parts of `text` ("a,,b": "a", "", "b"; "": one empty part).
std::vector<std::string> split(const std::string& text);

// "A<separator>B" as its two parts, or bounce::Error "<flag> <text>: expected <form>".
std::pair<std::string, std::string> splitPair(const std::string& flag, const std::string& text, char separator,
                                              const std::string& form);

// An image size WxH, each side in lo..16384.
struct Size {
  uint32_t width = 0, height = 0;
};
Size imageSize(const std::string& flag, const std::string& text, uint32_t lo = 1);

}  // namespace bounce::cli
