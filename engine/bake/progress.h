#pragma once
// Progress and cancellation for long bake stages. Stages call report() now and then (from any
// thread) and check cancelled(); a cancelled stage throws bake::Cancelled and leaves no
// partial result behind.
#include <atomic>
#include <functional>
#include <stdexcept>
#include <string>

namespace bounce::bake {

struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("bake cancelled") {}
};

struct Progress {
  // stage name, fraction done in [0,1]. May be called from several threads (serialised by
  // the callee); called at most a few hundred times per stage.
  std::function<void(const std::string& stage, double fraction)> report;
  const std::atomic<bool>* cancel = nullptr;  // set (e.g. by SIGINT) to stop

  void operator()(const std::string& stage, double fraction) const {
    if (report) report(stage, fraction);
  }
  bool cancelled() const { return cancel && cancel->load(std::memory_order_relaxed); }
  void throwIfCancelled() const {
    if (cancelled()) throw Cancelled();
  }
};

}  // namespace bounce::bake
