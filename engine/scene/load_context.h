#pragma once
// Internal to the glTF loader: who is being loaded, and how errors and warnings are worded
// ("<file>: <element>: <problem>"), so every message names the input the same way.
#include "engine/error.h"

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

namespace bounce::scene::detail {

struct LoadContext {
  std::string file;                    // as the user gave it
  std::vector<std::string>* warnings;  // Scene::warnings being filled

  // An empty element means the problem concerns the file as a whole.
  std::string message(const std::string& element, const std::string& problem) const {
    return element.empty() ? file + ": " + problem : file + ": " + element + ": " + problem;
  }
  [[noreturn]] void fail(const std::string& element, const std::string& problem) const {
    throw Error(message(element, problem));
  }
  void warn(const std::string& element, const std::string& problem) const {
    std::string line = message(element, problem);
    std::cerr << "warning: " << line << "\n";
    warnings->push_back(std::move(line));
  }
};

// glTF numbers are doubles; bounce works in floats. Values that overflow a float are errors.
inline bool finiteAsFloat(double v) { return std::isfinite(float(v)); }

// "meshes[2]" style element paths.
inline std::string indexed(const char* array, size_t index) {
  return std::string(array) + "[" + std::to_string(index) + "]";
}

}  // namespace bounce::scene::detail
