#pragma once
// The apps' wall clock for the times they print and record.
#include <chrono>

namespace bounce::cli {

inline double nowSeconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

inline double nowMs() { return 1000.0 * nowSeconds(); }

}  // namespace bounce::cli
