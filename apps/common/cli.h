#pragma once
// Command-line helpers shared by the apps (walkthrough, bake, reference).
#include <charconv>
#include <string>

#include "engine/bake/compression.h"
#include "engine/bake/form_factors.h"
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

// Rays per vertex of the vertex gather: 0 (none) or kMinVertexGatherRays..kMaxVertexGatherRays.
inline uint32_t vertexGatherRays(const std::string& flag, const std::string& text) {
  const uint32_t rays = number<uint32_t>(flag, text, 0, bake::kMaxVertexGatherRays);
  if (rays != 0 && rays < bake::kMinVertexGatherRays)
    throw Error(flag + " " + text + ": 0 (none) or " + std::to_string(bake::kMinVertexGatherRays) + ".." +
                std::to_string(bake::kMaxVertexGatherRays) + " rays per vertex");
  return rays;
}

// Where the compressed matrix keeps the first bounce (compression.h, FirstBounce).
inline bake::FirstBounce firstBounce(const std::string& flag, const std::string& text) {
  try {
    return bake::parseFirstBounce(text);
  } catch (const Error& e) {
    throw Error(flag + ": " + e.what());
  }
}

// on / off (--sender-samples).
inline bool onOff(const std::string& flag, const std::string& text) {
  if (text != "on" && text != "off") throw Error(flag + ": '" + text + "' is not on or off");
  return text == "on";
}

// The compression's drop budget (compression.h): a fraction 0..kMaxDropBudget.
inline float dropBudget(const std::string& flag, const std::string& text) {
  float value = -1;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !bake::validDropBudget(value))
    throw Error(flag + " " + text + ": expected a fraction of a receiver's light in 0.." +
                std::to_string(bake::kMaxDropBudget).substr(0, 4) + " (0: keep every block)");
  return value;
}

}  // namespace bounce::cli
