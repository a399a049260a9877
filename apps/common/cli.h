#pragma once
// Command-line helpers shared by the apps (walkthrough, bake, reference).
#include <charconv>
#include <string>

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

}  // namespace bounce::cli
