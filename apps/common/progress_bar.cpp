#include "apps/common/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace bounce::cli {
namespace {

double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

ProgressBar::ProgressBar(std::FILE* out)
    : out_(out), terminal_(::isatty(fileno(out)) == 1), start_(Clock::now()), stageStart_(start_), lastDraw_(start_) {}

void ProgressBar::report(const std::string& stage, double fraction) {
  std::lock_guard lock(mutex_);
  if (!std::isfinite(fraction)) fraction = 0;
  fraction = std::clamp(fraction, 0.0, 1.0);
  const Clock::time_point now = Clock::now();
  if (stage != stage_) {
    if (!stage_.empty() && terminal_) {
      draw(now);  // the finished stage's last state stays on screen
      std::fputc('\n', out_);
      lineOpen_ = false;
    }
    stage_ = stage;
    stageStart_ = now;
    fraction_ = fraction;
    lastTenth_ = -1;
    draw(now);
    return;
  }
  // Threads may report out of order: the bar never goes back.
  fraction_ = std::max(fraction_, fraction);
  if (terminal_) {
    if (now - lastDraw_ >= std::chrono::milliseconds(100)) draw(now);
  } else if (int(fraction_ * 10) > lastTenth_) {
    draw(now);
  }
}

void ProgressBar::draw(Clock::time_point now) {
  lastDraw_ = now;
  const int percent = int(fraction_ * 100);
  if (terminal_) {
    constexpr int kWidth = 24;
    const int filled = int(fraction_ * kWidth);
    std::string bar(size_t(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(out_, "\r%-16s [%s] %3d%%  %6.1f s  (total %.1f s)\033[K", stage_.c_str(), bar.c_str(), percent,
                 seconds(now - stageStart_), seconds(now - start_));
    lineOpen_ = true;
  } else {
    lastTenth_ = int(fraction_ * 10);
    std::fprintf(out_, "%s: %d%% (%.1f s)\n", stage_.c_str(), percent, seconds(now - stageStart_));
  }
  std::fflush(out_);
}

void ProgressBar::finish() {
  std::lock_guard lock(mutex_);
  if (terminal_ && lineOpen_) {
    draw(Clock::now());
    std::fputc('\n', out_);
    lineOpen_ = false;
  }
  std::fflush(out_);
}

}  // namespace bounce::cli
