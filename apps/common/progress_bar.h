#pragma once
// Progress of long work (bakes, benchmarks) on a stream (stderr): on a terminal one line per
// stage, redrawn in place at most 10 times a second - stage, bar, percent, elapsed time;
// otherwise (a log file, a pipe) plain lines at each tenth of a stage.
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace bounce::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::FILE* out);
  // Thread-safe: stages report from worker threads.
  void report(const std::string& stage, double fraction);
  // Ends the current line (call before printing anything else).
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  void draw(Clock::time_point now);

  std::mutex mutex_;
  std::FILE* out_;
  bool terminal_;
  std::string stage_;
  double fraction_ = 0;
  int lastTenth_ = -1;
  bool lineOpen_ = false;
  Clock::time_point start_, stageStart_, lastDraw_;
};

}  // namespace bounce::cli
