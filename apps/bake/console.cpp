#include "apps/bake/console.h"

#include <csignal>
#include <cstdio>

#include "apps/common/progress_bar.h"

namespace bounce::bakeapp {
namespace {

std::atomic<bool> g_cancel{false};
static_assert(std::atomic<bool>::is_always_lock_free);  // set from a signal handler
void onSignal(int) { g_cancel.store(true); }

}  // namespace

bool runInterruptible(const std::function<void(const bake::Progress&)>& work, const char* interrupted) {
  struct sigaction sa = {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  cli::ProgressBar bar(stderr);
  bake::Progress progress;
  progress.cancel = &g_cancel;
  progress.report = [&bar](const std::string& stage, double fraction) { bar.report(stage, fraction); };
  bool cancelled = false;
  try {
    work(progress);
  } catch (const bake::Cancelled&) {
    cancelled = true;
  } catch (...) {
    bar.finish();
    throw;
  }
  bar.finish();
  if (cancelled || g_cancel) {
    std::fprintf(stderr, "%s\n", interrupted);
    return false;
  }
  return true;
}

std::string mib(uint64_t bytes) {
  char text[64];
  std::snprintf(text, sizeof text, "%.2f MiB", double(bytes) / (1024.0 * 1024.0));
  return text;
}

void printStages(const std::vector<std::pair<std::string, double>>& stageSeconds) {
  std::printf("stages       ");
  double total = 0;
  for (const auto& [stage, seconds] : stageSeconds) {
    std::printf(" %s %.2f s,", stage.c_str(), seconds);
    total += seconds;
  }
  std::printf(" total %.2f s\n", total);
}

}  // namespace bounce::bakeapp
