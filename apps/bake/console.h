#pragma once
// What the bake app's modes (main.cpp: the bake file, store_mode.cpp: the patch store) share on
// the console: Ctrl-C with a progress bar, byte counts in MiB, stage times.
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "engine/bake/progress.h"

namespace bounce::bakeapp {

// Runs work(progress) with a progress bar on stderr and Ctrl-C (SIGINT, SIGTERM) as its
// cancellation; false when it was interrupted (bake::Cancelled), in which case `interrupted`
// went to stderr. A second signal kills at once: a stage that checks seldom must not trap the
// user. What else work throws passes through.
bool runInterruptible(const std::function<void(const bake::Progress&)>& work, const char* interrupted);

std::string mib(uint64_t bytes);  // "12.34 MiB"
// "stages        patches 0.12 s, form factors 3.40 s, total 3.52 s"
void printStages(const std::vector<std::pair<std::string, double>>& stageSeconds);

}  // namespace bounce::bakeapp
